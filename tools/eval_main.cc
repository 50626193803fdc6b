// mtq-eval: evaluates a learned MT-SAC policy with Meta-World's protocol
// (deterministic actions, a success at any step of a full-length episode).
//   mtq-eval --checkpoint FILE [--layout training|random|novelty] [--dynamics NAME]
//            [--episodes 50] [--json]
//   mtq-eval --config run.pbtxt --run-dir RUN [...]   (the newest checkpoint of the run)
// A checkpoint carries its SAC configuration, so --checkpoint needs no config.
// --layout: training = each task's fixed training layout; random = a new draw
// from Meta-World v2's ranges per episode; novelty = the single life's layouts
// (within --novelty, default 0.3 m, of the nominal one). Default: the config's env.
// Tasks: the config's env.tasks, else every task of the checkpoint's num_tasks.
// Prints a per-task success table and writes <run-dir>/eval.json.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>

#include <spdlog/spdlog.h>

#include "core/process.h"
#include "rl/checkpointer.h"
#include "rl/policy_eval.h"
#include "tasks/novelty.h"

int main(int argc, char** argv) {
  int64_t episodes = 5;
  double novelty = -1;
  bool json = false;
  bool stochastic = false;
  std::string checkpoint, layout, dynamics;
  return mtq::RunProcess(
      argc, argv, "eval", "Evaluates a checkpoint (or the newest one of a run).",
      [&](mtq::ProcessContext& ctx) {
        const auto& cfg = ctx.config();
        mtq::ckpt::Checkpoint c;
        if (!checkpoint.empty()) {
          c = mtq::rl::Checkpointer::Read(checkpoint);
        } else {
          if (ctx.loaded.file().empty())
            throw mtq::FlagError("give --checkpoint FILE, or --config and --run-dir");
          mtq::rl::Checkpointer ckpts(
              (std::filesystem::path(ctx.run_dir()) / "checkpoints").string(), 1 << 30);
          auto latest = ckpts.LoadLatest(&checkpoint);
          if (!latest) throw std::runtime_error("no checkpoint in " + ctx.run_dir());
          c = *latest;
        }
        mtq::rl::MtSac sac(mtq::rl::WithArchitectureOf(c, cfg.sac()), cfg.seed());
        sac.Load(c);
        mtq::rl::Policy policy = mtq::rl::Policy::FromParams(sac.ExportPolicy());
        std::vector<std::string> tasks(cfg.env().tasks().begin(), cfg.env().tasks().end());
        if (tasks.empty()) {
          // Every task the checkpoint's networks were built for (an MT10
          // prior's ten), in registry order: ids 0 .. num_tasks - 1.
          const auto& all = mtq::tasks::TaskNames();
          const size_t n = std::min<size_t>(sac.config().num_tasks(), all.size());
          tasks.assign(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(n));
        }
        mtq::tasks::TaskOptions options = mtq::tasks::OptionsFromConfig(cfg.env());
        if (layout == "training") {
          options.layout = mtq::tasks::LayoutKind::kNominal;
          options.novelty_radius = 0;
        } else if (layout == "random") {
          options.layout = mtq::tasks::LayoutKind::kMetaWorld;
        } else if (layout == "novelty") {
          options.layout = mtq::tasks::LayoutKind::kNominal;
          options.novelty_radius = mtq::tasks::kSeedNoveltyRadius;
        } else if (!layout.empty()) {
          throw mtq::FlagError("--layout: '" + layout + "' is not training, random or novelty");
        }
        if (novelty >= 0) {
          options.layout = mtq::tasks::LayoutKind::kNominal;
          options.novelty_radius = static_cast<float>(novelty);
        }
        if (!dynamics.empty()) {
          try {
            mtq::tasks::ApplyDynamicsPreset(dynamics, &options);
          } catch (const std::invalid_argument& e) {
            throw mtq::FlagError(std::string("--dynamics: ") + e.what());
          }
        }
        const std::string where =
            options.layout == mtq::tasks::LayoutKind::kMetaWorld
                ? "Meta-World's random layouts"
                : (options.novelty_radius > 0
                       ? "layouts within " + std::to_string(options.novelty_radius) + " m"
                       : "the training layouts");
        spdlog::info("evaluating {} (update {}) on {} tasks x {} episodes, {} actions, {}",
                     checkpoint, c.update_step(), tasks.size(), episodes,
                     stochastic ? "sampled" : "deterministic", where);
        const auto rows = mtq::rl::EvaluatePolicy(policy, tasks, static_cast<int>(episodes),
                                                  cfg.seed() + 100000, options, !stochastic);
        std::ofstream(std::filesystem::path(ctx.run_dir()) / "eval.json")
            << mtq::rl::EvalJson(rows) << "\n";
        std::cout << (json ? mtq::rl::EvalJson(rows) + "\n" : mtq::rl::EvalTable(rows));
        return 0;
      },
      [&](mtq::FlagParser* flags) {
        flags->AddInt("episodes", &episodes, "episodes per task");
        flags->AddString("layout", &layout, "training | random | novelty (default: the config's)");
        flags->AddDouble("novelty", &novelty, "novelty radius in m (implies the nominal layout)");
        flags->AddString("dynamics", &dynamics,
                         "a dynamics preset of tasks/novelty.h: gravity-0.5, gravity-1.5, wind, "
                         "friction-0.3, mass-3");
        flags->AddBool("json", &json, "print JSON");
        flags->AddBool("stochastic", &stochastic, "sample actions instead of taking the mean");
        flags->AddString("checkpoint", &checkpoint, "a checkpoint file (default: the newest)");
      },
      /*config_required=*/false);
}
