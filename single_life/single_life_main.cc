// mtq-single-life: the single-life experiments, in-process and in lockstep.
//   mtq-single-life --config deploy/configs/single_life.pbtxt --run-dir RUN
//       [--masking both|on|off] [--tasks a,b] [--trials N] [--max-steps N]
//       [--methods mt-qwale,mt-sac-finetune] [--prior-dir DIR] [--novelty SPEC]
//       [--plan-distributed]
// Runs tasks x trials x methods x maskings, one life each, and appends one JSON
// line per life to RUN/results/lives.jsonl. Resumable: lives already in the
// file (task, method, masking, seed) are skipped.
// --plan-distributed runs nothing: for each pending life it writes the cluster
// config of the distributed mode to RUN/lives/<life>/life.pbtxt and prints one
// JSON line {key, config, run_dir}; `launch/mtq single-life --distributed`
// starts those clusters one after another.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>

#include <spdlog/spdlog.h>

#include "core/json.h"
#include "core/process.h"
#include "google/protobuf/text_format.h"
#include "single_life/distributed.h"
#include "single_life/life.h"
#include "tasks/novelty.h"
#include "tasks/task.h"

namespace {

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  namespace sl = mtq::single_life;
  std::string masking = "both", tasks_flag, methods_flag, prior_dir_flag, novelty_flag;
  int64_t trials = 0, max_steps = 0;
  bool plan_distributed = false;
  return mtq::RunProcess(
      argc, argv, "single-life", "Single-life experiments (in-process, lockstep).",
      [&](mtq::ProcessContext& ctx) {
        mtq::config::RunConfig cfg = ctx.config();
        auto* slc = cfg.mutable_single_life();
        if (trials > 0) slc->set_trials_per_task(static_cast<uint32_t>(trials));
        if (max_steps > 0) slc->set_max_steps(static_cast<uint64_t>(max_steps));
        if (!novelty_flag.empty()) slc->set_novelty(novelty_flag);
        try {
          slc->set_novelty(mtq::tasks::CanonicalNovelty(slc->novelty()));
        } catch (const std::invalid_argument& e) {
          throw mtq::FlagError(
              std::string(novelty_flag.empty() ? "single_life.novelty" : "--novelty") + ": " +
              e.what());
        }
        spdlog::info("novelty {}", slc->novelty());
        if (slc->lockstep_k() == 0 && !plan_distributed)
          spdlog::warn(
              "lockstep_k 0: the asynchronous mode is `launch/mtq single-life --distributed`; "
              "running lockstep with k = 1");

        std::vector<std::string> tasks = Split(tasks_flag);
        if (tasks.empty()) tasks.assign(cfg.env().tasks().begin(), cfg.env().tasks().end());
        if (tasks.empty()) tasks = mtq::tasks::MtQwaleTasks();
        for (const auto& t : tasks)
          if (mtq::tasks::TaskId(t) < 0) throw std::invalid_argument("unknown task " + t);

        std::vector<mtq::storage::Method> methods;
        for (const auto& m : Split(methods_flag)) {
          mtq::storage::Method x;
          if (!mtq::storage::ParseMethod(m, &x)) throw std::invalid_argument("unknown method " + m);
          methods.push_back(x);
        }
        if (methods.empty())
          for (int m : slc->methods()) methods.push_back(static_cast<mtq::storage::Method>(m));
        if (methods.empty())
          methods = {mtq::config::SingleLifeConfig::MT_QWALE,
                     mtq::config::SingleLifeConfig::MT_SAC_FINETUNE,
                     mtq::config::SingleLifeConfig::MT_SAC_FROZEN};

        std::vector<bool> maskings;
        if (masking == "both")
          maskings = {false, true};
        else if (masking == "off")
          maskings = {false};
        else if (masking == "on")
          maskings = {true};
        else
          throw std::invalid_argument("--masking must be both, on or off");

        std::string prior_dir = !prior_dir_flag.empty()    ? prior_dir_flag
                                : slc->prior_dir().empty() ? "deploy/prior"
                                                           : slc->prior_dir();
        prior_dir = mtq::ResolveRepoPath(prior_dir);
        spdlog::info("prior {}", prior_dir);
        const sl::Prior prior = sl::LoadPrior(prior_dir);
        spdlog::info("prior: {} transitions, Q range [{}, {}], update {}", prior.data.size,
                     prior.q_min, prior.q_max, prior.checkpoint.update_step());

        const fs::path results = fs::path(ctx.run_dir()) / "results";
        fs::create_directories(results);
        const fs::path file = results / "lives.jsonl";
        std::set<std::string> done;
        {
          std::ifstream in(file);
          std::string line;
          while (std::getline(in, line)) {
            const std::string key = mtq::storage::ResultKey(line);
            if (!key.empty()) done.insert(key);
          }
        }
        const size_t total =
            tasks.size() * slc->trials_per_task() * methods.size() * maskings.size();
        size_t index = 0, ran = 0, skipped = 0;
        for (const auto& t : tasks) {
          for (uint32_t trial = 0; trial < slc->trials_per_task(); ++trial) {
            // One seed per task x trial: every method and masking lives in the same layout.
            const uint64_t seed = cfg.seed() * 100000 + trial;
            for (bool mask : maskings) {
              for (mtq::storage::Method m : methods) {
                ++index;
                if (mtq::StopRequested()) return 130;
                const std::string key = mtq::storage::ResultKey(t, m, mask, seed, slc->novelty());
                if (done.count(key)) {
                  ++skipped;
                  continue;
                }
                if (plan_distributed) {
                  if (!sl::RunsDistributed(m)) {  // the launcher runs it lockstep
                    std::cout << mtq::JsonText(
                                     mtq::Json{{"lockstep_method", mtq::storage::MethodName(m)}})
                              << std::endl;
                    ++skipped;
                    continue;
                  }
                  const fs::path dir = fs::path(ctx.run_dir()) / "lives" /
                                       sl::LifeDirName(t, m, mask, seed, slc->novelty());
                  fs::create_directories(dir);
                  const auto life = sl::DistributedLifeConfig(cfg, t, m, mask, seed, prior_dir,
                                                              &prior.checkpoint);
                  std::string text;
                  google::protobuf::TextFormat::PrintToString(life, &text);
                  std::ofstream life_file((dir / "life.pbtxt").string());
                  life_file << "# One distributed single life, written by mtq-single-life "
                               "--plan-distributed.\n"
                            << text;
                  life_file.close();
                  if (!life_file)
                    throw std::runtime_error("cannot write " + (dir / "life.pbtxt").string());
                  std::cout << mtq::JsonText(mtq::Json{{"key", key},
                                                       {"config", (dir / "life.pbtxt").string()},
                                                       {"run_dir", (dir / "run").string()}})
                            << std::endl;
                  ++ran;
                  continue;
                }
                sl::LifeOptions o;
                o.config = cfg;
                o.task = t;
                o.method = m;
                o.mask_goal = mask;
                o.seed = seed;
                o.prior = &prior;
                const mtq::storage::LifeResult r = sl::RunLife(o);
                const std::string error =
                    mtq::storage::AppendResultLine(file.string(), mtq::storage::ResultJson(r));
                if (!error.empty()) throw std::runtime_error(error);
                ++ran;
                std::cout << "[" << index << "/" << total << "] " << t << " "
                          << mtq::storage::MethodName(m) << " masking " << (mask ? "on" : "off")
                          << " seed " << seed << ": "
                          << (r.success ? "success after " + std::to_string(r.steps) + " steps"
                                        : "no success in " + std::to_string(r.steps) + " steps")
                          << " (" << r.wall_s << " s)" << std::endl;
              }
            }
          }
        }
        if (plan_distributed) return 0;
        std::cout << "done: " << ran << " lives run, " << skipped << " already in " << file.string()
                  << std::endl;
        return 0;
      },
      [&](mtq::FlagParser* flags) {
        flags->AddString("masking", &masking, "goal masking: both|on|off (default both)");
        flags->AddString("tasks", &tasks_flag,
                         "comma-separated tasks (default env.tasks or the seven)");
        flags->AddInt("trials", &trials, "trials per task (default single_life.trials_per_task)");
        flags->AddInt("max-steps", &max_steps,
                      "step limit per life (default single_life.max_steps)");
        flags->AddString(
            "methods", &methods_flag,
            "comma-separated: mt-qwale,mt-sac-finetune,mt-sac-frozen,qwale-single-task,"
            "mt-qwale-env-reward");
        flags->AddString("novelty", &novelty_flag,
                         "what is new in the life's world: layout (default, the seed's), "
                         "gravity-0.5, gravity-1.5, wind, friction-0.3, mass-3 (any strength: "
                         "gravity-X, wind-X, friction-X, mass-X), or layout+NAME");
        flags->AddString("prior-dir", &prior_dir_flag,
                         "prior folder (default single_life.prior_dir)");
        flags->AddBool("plan-distributed", &plan_distributed,
                       "write the distributed mode's per-life configs and print them; run nothing");
      });
}
