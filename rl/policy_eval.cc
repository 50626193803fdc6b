#include "rl/policy_eval.h"

#include <cstdio>
#include <random>
#include <sstream>
#include <stdexcept>

#include "core/json.h"

namespace mtq::rl {

std::vector<TaskEval> EvaluatePolicy(rl::Policy& policy, const std::vector<std::string>& names,
                                     int episodes, uint64_t seed, const tasks::TaskOptions& options,
                                     bool deterministic) {
  std::vector<TaskEval> rows;
  std::mt19937_64 rng(seed);
  if (options.stream == tasks::LayoutStream::kLife)
    throw std::invalid_argument("EvaluatePolicy: an evaluation on the lives' layouts");
  for (const std::string& name : names) {
    auto task = tasks::MakeTask(name, options);
    TaskEval row;
    row.task = name;
    double steps_sum = 0;
    for (int e = 0; e < episodes; ++e) {
      task->Reset(seed + e);
      double ret = 0;
      int first = -1;
      while (true) {
        const auto a = policy.Act(task->observation().data(), task->id(), deterministic, rng);
        const tasks::StepResult r = task->Step(a);
        ret += r.reward;
        if (r.success && first < 0) first = task->steps();
        if (r.truncated) break;
      }
      ++row.episodes;
      row.mean_return += ret / episodes;
      if (first >= 0) {
        ++row.successes;
        steps_sum += first;
      }
    }
    if (row.successes > 0) row.mean_steps_to_success = steps_sum / row.successes;
    rows.push_back(row);
  }
  return rows;
}

std::string EvalTable(const std::vector<TaskEval>& rows) {
  std::ostringstream os;
  char line[160];
  std::snprintf(line, sizeof(line), "%-22s %9s %12s %14s\n", "task", "success", "mean return",
                "steps to succ.");
  os << line;
  double total = 0;
  for (const auto& r : rows) {
    const double rate = r.episodes ? static_cast<double>(r.successes) / r.episodes : 0;
    total += rate;
    std::snprintf(line, sizeof(line), "%-22s %4d/%-4d %12.1f %14s\n", r.task.c_str(), r.successes,
                  r.episodes, r.mean_return,
                  r.mean_steps_to_success < 0
                      ? "-"
                      : std::to_string(static_cast<int>(r.mean_steps_to_success)).c_str());
    os << line;
  }
  std::snprintf(line, sizeof(line), "%-22s %9.2f\n", "mean success rate",
                rows.empty() ? 0.0 : total / rows.size());
  os << line;
  return os.str();
}

std::string EvalJson(const std::vector<TaskEval>& rows) {
  std::ostringstream os;
  os << "[";
  for (size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    os << (i ? "," : "")
       << JsonText(Json{
              {"task", r.task},
              {"episodes", r.episodes},
              {"successes", r.successes},
              {"success_rate", r.episodes ? static_cast<double>(r.successes) / r.episodes : 0.0},
              {"mean_return", r.mean_return},
              {"mean_steps_to_success", r.mean_steps_to_success}});
  }
  os << "]";
  return os.str();
}

}  // namespace mtq::rl
