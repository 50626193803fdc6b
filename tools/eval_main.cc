// mtq-eval: evaluates the newest learner checkpoint of a run folder.
//   mtq-eval --config run.pbtxt --run-dir RUN [--episodes 5] [--novelty 0] [--stochastic]
//            [--checkpoint FILE] [--json]
// Prints a per-task success table and writes <run-dir>/eval.json.
#include <filesystem>
#include <fstream>
#include <iostream>

#include <spdlog/spdlog.h>

#include "core/process.h"
#include "rl/checkpointer.h"
#include "rl/policy_eval.h"

int main(int argc, char** argv) {
  int64_t episodes = 5;
  double novelty = -1;
  bool json = false;
  bool stochastic = false;
  std::string checkpoint;
  return mtq::RunProcess(
      argc, argv, "eval", "Evaluates the newest checkpoint of a run.",
      [&](mtq::ProcessContext& ctx) {
        const auto& cfg = ctx.config();
        mtq::ckpt::Checkpoint c;
        if (!checkpoint.empty()) {
          c = mtq::rl::Checkpointer::Read(checkpoint);
        } else {
          mtq::rl::Checkpointer ckpts(
              (std::filesystem::path(ctx.run_dir()) / "checkpoints").string(), 1 << 30);
          auto latest = ckpts.LoadLatest(&checkpoint);
          if (!latest) throw std::runtime_error("no checkpoint in " + ctx.run_dir());
          c = *latest;
        }
        mtq::rl::MtSac sac(cfg.sac(), cfg.seed());
        sac.Load(c);
        mtq::rl::Policy policy = mtq::rl::Policy::FromParams(sac.ExportPolicy());
        std::vector<std::string> tasks(cfg.env().tasks().begin(), cfg.env().tasks().end());
        if (tasks.empty()) tasks = mtq::tasks::MtQwaleTasks();
        mtq::tasks::TaskOptions options = mtq::tasks::OptionsFromConfig(cfg.env());
        if (novelty >= 0) options.novelty_radius = static_cast<float>(novelty);
        spdlog::info("evaluating {} (update {}) on {} tasks x {} episodes, {} actions", checkpoint,
                     c.update_step(), tasks.size(), episodes,
                     stochastic ? "sampled" : "deterministic");
        const auto rows = mtq::rl::EvaluatePolicy(policy, tasks, static_cast<int>(episodes),
                                                  cfg.seed() + 100000, options, !stochastic);
        std::ofstream(std::filesystem::path(ctx.run_dir()) / "eval.json")
            << mtq::rl::EvalJson(rows) << "\n";
        std::cout << (json ? mtq::rl::EvalJson(rows) + "\n" : mtq::rl::EvalTable(rows));
        return 0;
      },
      [&](mtq::FlagParser* flags) {
        flags->AddInt("episodes", &episodes, "episodes per task");
        flags->AddDouble("novelty", &novelty, "novelty radius (default: the config's)");
        flags->AddBool("json", &json, "print JSON");
        flags->AddBool("stochastic", &stochastic, "sample actions instead of taking the mean");
        flags->AddString("checkpoint", &checkpoint, "a checkpoint file (default: the newest)");
      });
}
