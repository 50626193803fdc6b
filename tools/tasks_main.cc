// mtq-tasks: list the tasks, evaluate a policy, benchmark the physics.
//   mtq-tasks list
//   mtq-tasks run --task NAME|all --policy scripted|random --episodes N --seed S
//                 [--novelty R] [--mask-goal] [--max-steps N] [--stop-on-success] [--json]
//   mtq-tasks bench [--task NAME|all] [--steps N] [--json]
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/json.h"
#include "tasks/runner.h"
#include "tasks/task.h"

namespace {

using namespace mtq::tasks;

constexpr const char* kUsage =
    "usage:\n"
    "  mtq-tasks list\n"
    "  mtq-tasks run --task NAME|all --policy scripted|random [--episodes N] [--seed S]\n"
    "                [--novelty R] [--mask-goal] [--max-steps N] [--stop-on-success] [--json]\n"
    "  mtq-tasks bench [--task NAME|all] [--steps N] [--json]\n";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Args {
  std::string task = "all", policy = "scripted";
  int episodes = 10, steps = 2000, max_steps = 500;
  uint64_t seed = 0;
  float novelty = 0;
  bool mask_goal = false, json = false, stop_on_success = false;
};

long ParseInt(const std::string& flag, const std::string& v, long lo) {
  char* end = nullptr;
  long x = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end || x < lo)
    throw UsageError(flag + ": expected an integer >= " + std::to_string(lo) + ", got '" + v + "'");
  return x;
}

Args Parse(const std::string& command, int argc, char** argv) {
  Args a;
  for (int i = 2; i < argc; ++i) {
    const std::string f = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw UsageError(f + " needs a value");
      return argv[++i];
    };
    const bool run = command == "run";
    if (f == "--task") {
      a.task = value();
    } else if (f == "--json") {
      a.json = true;
    } else if (run && f == "--policy") {
      a.policy = value();
      if (a.policy != "scripted" && a.policy != "random") {
        throw UsageError("--policy: expected scripted or random, got '" + a.policy + "'");
      }
    } else if (run && f == "--episodes") {
      a.episodes = static_cast<int>(ParseInt(f, value(), 1));
    } else if (run && f == "--seed") {
      a.seed = static_cast<uint64_t>(ParseInt(f, value(), 0));
    } else if (run && f == "--max-steps") {
      a.max_steps = static_cast<int>(ParseInt(f, value(), 1));
    } else if (run && f == "--novelty") {
      const std::string v = value();
      char* end = nullptr;
      a.novelty = std::strtof(v.c_str(), &end);
      if (v.empty() || *end || !(a.novelty >= 0))
        throw UsageError("--novelty: expected a radius >= 0, got '" + v + "'");
    } else if (run && f == "--mask-goal") {
      a.mask_goal = true;
    } else if (run && f == "--stop-on-success") {
      a.stop_on_success = true;
    } else if (!run && f == "--steps") {
      a.steps = static_cast<int>(ParseInt(f, value(), 1));
    } else {
      throw UsageError("unknown flag '" + f + "' for '" + command + "'");
    }
  }
  if (a.task != "all" && TaskId(a.task) < 0) {
    std::string valid;
    for (const auto& n : TaskNames()) valid += (valid.empty() ? "" : ", ") + n;
    throw UsageError("unknown task '" + a.task + "'; valid tasks: all, " + valid);
  }
  return a;
}

std::vector<std::string> Selected(const Args& a) {
  if (a.task == "all") return TaskNames();
  return {a.task};
}

int List() {
  for (const auto& n : TaskNames()) {
    const int id = TaskId(n);
    std::printf("%d %s%s\n", id, n.c_str(), id < 7 ? "" : " (extra)");
  }
  return 0;
}

int Run(const Args& a) {
  TaskOptions o;
  o.novelty_radius = a.novelty;
  o.mask_goal = a.mask_goal;
  o.max_episode_steps = a.max_steps;
  const PolicyKind kind = a.policy == "random" ? PolicyKind::kRandom : PolicyKind::kScripted;
  if (a.json)
    std::printf("[");
  else
    std::printf("%-22s %8s %12s %12s %9s\n", "task", "success", "mean_return", "steps_to_ok",
                "unstable");
  bool first = true;
  for (const auto& n : Selected(a)) {
    const EvalResult r = Evaluate(n, kind, a.episodes, a.seed, o, a.stop_on_success);
    if (a.json) {
      const mtq::Json row{{"task", n},
                          {"policy", a.policy},
                          {"episodes", r.episodes},
                          {"success_rate", r.success_rate},
                          {"mean_return", r.mean_return},
                          {"mean_steps_to_success", r.mean_steps_to_success},
                          {"unstable", r.unstable},
                          {"novelty", a.novelty},
                          {"mask_goal", a.mask_goal}};
      std::printf("%s\n %s", first ? "" : ",", mtq::JsonText(row).c_str());
    } else {
      std::printf("%-22s %7.1f%% %12.2f %12.1f %9d\n", n.c_str(), 100 * r.success_rate,
                  r.mean_return, r.mean_steps_to_success, r.unstable);
    }
    std::fflush(stdout);
    first = false;
  }
  if (a.json) std::printf("\n]\n");
  return 0;
}

int RunBench(const Args& a) {
  if (a.json)
    std::printf("[");
  else
    std::printf("%-22s %12s %12s %7s %6s\n", "task", "env_steps/s", "raw_steps/s", "ratio", "ncon");
  bool first = true;
  double min_ratio = 1e9;
  for (const auto& n : Selected(a)) {
    const BenchResult b = Bench(n, a.steps);
    min_ratio = std::min(min_ratio, b.ratio);
    if (a.json) {
      const mtq::Json row{{"task", n},
                          {"steps", b.steps},
                          {"env_steps_per_s", b.env_steps_per_s},
                          {"raw_steps_per_s", b.raw_steps_per_s},
                          {"ratio", b.ratio},
                          {"ncon_mean", b.ncon_mean}};
      std::printf("%s\n %s", first ? "" : ",", mtq::JsonText(row).c_str());
    } else {
      std::printf("%-22s %12.0f %12.0f %7.3f %6.1f\n", n.c_str(), b.env_steps_per_s,
                  b.raw_steps_per_s, b.ratio, b.ncon_mean);
    }
    std::fflush(stdout);
    first = false;
  }
  if (a.json)
    std::printf("\n]\n");
  else
    std::printf("min ratio %.3f (goal >= 0.9); raw = %d x mj_step per env step\n", min_ratio,
                kFrameSkip);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  const std::string command = argv[1];
  try {
    if (command == "list") {
      if (argc > 2) throw UsageError("list takes no flags");
      return List();
    }
    if (command == "run") return Run(Parse(command, argc, argv));
    if (command == "bench") return RunBench(Parse(command, argc, argv));
    if (command == "-h" || command == "--help" || command == "help") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    throw UsageError("unknown command '" + command + "'");
  } catch (const UsageError& e) {
    std::fprintf(stderr, "mtq-tasks: %s\n%s", e.what(), kUsage);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mtq-tasks: error: %s\n", e.what());
    return 1;
  }
}
