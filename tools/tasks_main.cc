// mtq-tasks: list the tasks, evaluate a policy, benchmark the physics (CLI11 subcommands).
//   mtq-tasks list
//   mtq-tasks run --task NAME|all --policy scripted|random --episodes N --seed S
//                 [--layout nominal|metaworld] [--novelty R] [--mask-goal] [--max-steps N]
//                 [--stop-on-success] [--json]
//   mtq-tasks bench [--task NAME|all] [--steps N] [--json]
//   mtq-tasks coverage [--task NAME|all] [--novelty 0.3] [--samples N]
//       the share of the single life's novelty layouts inside Meta-World's ranges
#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/cli.h"
#include "core/json.h"
#include "tasks/runner.h"
#include "tasks/task.h"

namespace {

using namespace mtq::tasks;

struct Args {
  std::string task = "all", policy = "scripted", layout = "nominal";
  int episodes = 10, steps = 2000, max_steps = 500, samples = 10000;
  uint64_t seed = 0;
  float novelty = 0;
  bool mask_goal = false, json = false, stop_on_success = false;
};

// --task: "all" or one of the suite's names.
std::string CheckTask(const std::string& task) {
  if (task == "all" || TaskId(task) >= 0) return "";
  std::string valid;
  for (const auto& n : TaskNames()) valid += (valid.empty() ? "" : ", ") + n;
  return "unknown task '" + task + "'; valid tasks: all, " + valid;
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
  o.layout = a.layout == "metaworld" ? LayoutKind::kMetaWorld : LayoutKind::kNominal;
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
                          {"layout", a.layout},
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

int Coverage(const Args& a) {
  const float r = a.novelty > 0 ? a.novelty : mtq::tasks::kSeedNoveltyRadius;
  std::printf("%-22s %9s %9s %9s %11s %11s   (novelty r = %.2f m, %d layouts per task)\n", "task",
              "object", "goal", "both", "median_d_m", "p90_d_m", r, a.samples);
  for (const auto& n : Selected(a)) {
    const LayoutCoverage c = NoveltyInsideRanges(n, r, a.samples);
    std::printf("%-22s %8.1f%% %8.1f%% %8.1f%% %11.3f %11.3f\n", n.c_str(), 100 * c.object,
                100 * c.goal, 100 * c.both, c.object_distance_median, c.object_distance_p90);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("The MuJoCo task suite on its own: scripted or random policies, novelty, speed.",
               "mtq-tasks");
  app.require_subcommand(1);
  mtq::UseLastOfRepeatedFlags(&app);
  Args a;
  app.add_subcommand("list", "the tasks, their ids and training layouts");
  CLI::App* run = app.add_subcommand("run", "episodes of a scripted or random policy");
  CLI::App* bench = app.add_subcommand("bench", "env steps per second against raw mj_step");
  CLI::App* coverage = app.add_subcommand(
      "coverage", "the share of novelty layouts inside Meta-World's random ranges");
  for (CLI::App* sub : {run, bench, coverage}) {
    sub->add_option("--task", a.task, "a task name, or all")
        ->check(CheckTask)
        ->capture_default_str();
    sub->add_flag("--json", a.json, "one JSON object per task");
  }
  run->add_option("--policy", a.policy, "scripted or random")
      ->check(CLI::IsMember({"scripted", "random"}))
      ->capture_default_str();
  run->add_option("--episodes", a.episodes, "episodes per task")
      ->check(CLI::Range(1, std::numeric_limits<int>::max()))
      ->capture_default_str();
  run->add_option("--seed", a.seed, "first episode's seed")->capture_default_str();
  run->add_option("--layout", a.layout, "nominal (training layout or --novelty) or metaworld")
      ->check(CLI::IsMember({"nominal", "metaworld"}))
      ->capture_default_str();
  coverage->add_option("--novelty", a.novelty, "the novelty radius (m; default 0.3)");
  coverage->add_option("--samples", a.samples, "layouts per task")
      ->check(CLI::Range(1, 10000000))
      ->capture_default_str();
  run->add_option("--novelty", a.novelty, "objects moved within this radius (m)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  run->add_flag("--mask-goal", a.mask_goal, "zero the goal in the observation");
  run->add_option("--max-steps", a.max_steps, "steps per episode")
      ->check(CLI::Range(1, std::numeric_limits<int>::max()))
      ->capture_default_str();
  run->add_flag("--stop-on-success", a.stop_on_success, "end an episode at its first success");
  bench->add_option("--steps", a.steps, "steps per repeat")
      ->check(CLI::Range(1, std::numeric_limits<int>::max()))
      ->capture_default_str();
  if (const auto exit_code = mtq::ParseCommandLine(&app, argc, argv)) return *exit_code;
  try {
    if (run->parsed()) return Run(a);
    if (bench->parsed()) return RunBench(a);
    if (coverage->parsed()) return Coverage(a);
    return List();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mtq-tasks: %s\n", e.what());
    return 1;
  }
}
