// mtq-single-life: the single-life experiments, in-process and in lockstep.
//   mtq-single-life --config deploy/configs/single_life.pbtxt --run-dir RUN
//       [--masking both|on|off] [--tasks a,b] [--trials N] [--max-steps N]
//       [--methods mt-qwale,mt-sac-finetune] [--prior-dir DIR] [--novelty SPEC]
//       [--plan-distributed] [--shard I/N] [--screen [--hard-lives FILE]]
//       [--lives FILE [--per-task K]]
// Runs the protocol's lives (single_life/protocol.h: tasks x trials x
// maskings, or the hard lives of a screen) x methods, one life each, and
// appends one JSON line per life to RUN/results/lives.jsonl (a shard's to
// lives-I-of-N.jsonl). Resumable: lives already in any of the run's rows
// files are skipped. --screen runs the frozen prior alone and, once every
// candidate has its row, writes the lives it failed to a hard-life file.
// --plan-distributed runs nothing: for each pending life it writes the cluster
// config of the distributed mode to RUN/lives/<life>/life.pbtxt and prints one
// JSON line {key, config, run_dir}; `launch/mtq single-life --distributed`
// starts those clusters one after another.
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <limits>
#include <set>
#include <sstream>

#include <spdlog/spdlog.h>

#include "core/process.h"
#include "single_life/life.h"
#include "single_life/protocol.h"
#include "tasks/novelty.h"
#include "tasks/task.h"

namespace {

namespace fs = std::filesystem;
namespace sl = mtq::single_life;
using SL = mtq::config::SingleLifeConfig;

struct Flags {
  std::string masking = "both", tasks, methods, prior_dir, novelty, shard, lives, hard_lives;
  std::string precision;
  int64_t trials = 0, max_steps = 0, per_task = 0, progress_every = 10000, frozen_salt = -1;
  bool plan_distributed = false, screen = false, disc_only = false;
};

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

// The flags that override single_life's fields, the novelty made canonical.
void ApplyOverrides(const Flags& f, SL* slc) {
  if (f.trials > 0) slc->set_trials_per_task(static_cast<uint32_t>(f.trials));
  if (f.max_steps > 0) slc->set_max_steps(static_cast<uint64_t>(f.max_steps));
  if (f.frozen_salt >= 0) slc->set_frozen_action_salt(static_cast<uint64_t>(f.frozen_salt));
  if (!f.precision.empty()) slc->set_precision(f.precision);
  if (!f.novelty.empty()) slc->set_novelty(f.novelty);
  if (f.disc_only) slc->set_add_env_reward(false);
  try {
    slc->set_novelty(mtq::tasks::CanonicalNovelty(slc->novelty()));
  } catch (const std::invalid_argument& e) {
    throw mtq::FlagError(std::string(f.novelty.empty() ? "single_life.novelty" : "--novelty") +
                         ": " + e.what());
  }
  spdlog::info("novelty {}", slc->novelty());
  if (slc->lockstep_k() == 0 && !f.plan_distributed)
    spdlog::warn(
        "lockstep_k 0: the asynchronous mode is `launch/mtq single-life --distributed`; "
        "running lockstep with k = 1");
}

// --tasks, else env.tasks, else the seven.
std::vector<std::string> TasksOf(const Flags& f, const mtq::config::RunConfig& cfg) {
  std::vector<std::string> tasks = Split(f.tasks);
  if (tasks.empty()) tasks.assign(cfg.env().tasks().begin(), cfg.env().tasks().end());
  if (tasks.empty()) tasks = mtq::tasks::MtQwaleTasks();
  for (const auto& t : tasks)
    if (mtq::tasks::TaskId(t) < 0) throw std::invalid_argument("unknown task " + t);
  return tasks;
}

// --methods, else single_life.methods, else MT-QWALE, fine-tune and frozen.
std::vector<mtq::storage::Method> MethodsOf(const Flags& f, const SL& slc) {
  std::vector<mtq::storage::Method> methods;
  for (const auto& m : Split(f.methods)) {
    mtq::storage::Method x;
    if (!mtq::storage::ParseMethod(m, &x)) throw std::invalid_argument("unknown method " + m);
    methods.push_back(x);
  }
  if (methods.empty())
    for (int m : slc.methods()) methods.push_back(static_cast<mtq::storage::Method>(m));
  if (methods.empty()) methods = {SL::MT_QWALE, SL::MT_SAC_FINETUNE, SL::MT_SAC_FROZEN};
  return methods;
}

std::vector<bool> MaskingsOf(const Flags& f) {
  if (f.masking == "both") return {false, true};
  if (f.masking == "off") return {false};
  if (f.masking == "on") return {true};
  throw mtq::FlagError("--masking must be both, on or off");
}

// The hard lives of a screen (--lives): of its prior, at its budget or a
// stage of it, under its novelty; those of these tasks and maskings, the
// first --per-task of each task.
std::vector<sl::LifeSpec> HardLivesOf(const Flags& f, const sl::Prior& prior,
                                      const std::string& prior_dir,
                                      const std::vector<std::string>& tasks,
                                      const std::vector<bool>& maskings, SL* slc) {
  const sl::HardLives hard = sl::ReadHardLives(f.lives);
  if (hard.prior != prior.checksum)
    throw std::runtime_error(f.lives + ": screened with prior " + hard.prior + ", this prior (" +
                             prior_dir + ") is " + prior.checksum);
  // A shorter budget is a stage of the screened one: the frozen prior
  // fails those lives within it too (a lockstep life's first N steps
  // are the same whatever its budget).
  if (f.max_steps > 0 && static_cast<uint64_t>(f.max_steps) > hard.max_steps)
    throw mtq::FlagError("--max-steps " + std::to_string(f.max_steps) + ": " + f.lives +
                         " was screened at " + std::to_string(hard.max_steps) +
                         " steps; a life may be a stage of that budget, not longer");
  if (!f.novelty.empty() && slc->novelty() != hard.novelty)
    throw mtq::FlagError("--novelty " + slc->novelty() + ": " + f.lives + " was screened under " +
                         hard.novelty);
  slc->set_max_steps(f.max_steps > 0 ? static_cast<uint64_t>(f.max_steps) : hard.max_steps);
  slc->set_novelty(hard.novelty);
  const std::set<std::string> wanted(tasks.begin(), tasks.end());
  std::vector<sl::LifeSpec> lives;
  for (const auto& l : hard.lives)
    if ((f.tasks.empty() || wanted.count(l.task)) &&
        std::count(maskings.begin(), maskings.end(), l.mask_goal) > 0)
      lives.push_back(l);
  lives = sl::FirstPerTask(lives, static_cast<int>(f.per_task));
  if (lives.empty())
    throw std::runtime_error(f.lives + ": none of its " + std::to_string(hard.lives.size()) +
                             " hard lives is of these tasks and masking (--tasks, --masking): "
                             "screen for them first");
  spdlog::info("{} hard lives of {} ({} steps, novelty {})", lives.size(), f.lives, hard.max_steps,
               hard.novelty);
  return lives;
}

void AddFlags(Flags* f, mtq::FlagParser* flags) {
  flags->AddString("masking", &f->masking, "goal masking: both|on|off (default both)");
  flags->AddString("tasks", &f->tasks, "comma-separated tasks (default env.tasks or the seven)");
  flags->AddInt("trials", &f->trials, "trials per task (default single_life.trials_per_task)");
  flags->AddInt("max-steps", &f->max_steps, "step limit per life (default single_life.max_steps)");
  flags->AddString("methods", &f->methods,
                   "comma-separated: mt-qwale,mt-sac-finetune,mt-sac-frozen,qwale-single-task,"
                   "mt-qwale-env-reward,mt-qwale-uniform-weights");
  flags->AddString("novelty", &f->novelty,
                   "what is new in the life's world: layout (default, the seed's), "
                   "gravity-0.5, gravity-1.5, wind, friction-0.3, mass-3 (any strength: "
                   "gravity-X, wind-X, friction-X, mass-X), or layout+NAME");
  flags->AddString("prior-dir", &f->prior_dir, "prior folder (default single_life.prior_dir)");
  flags->AddBool("plan-distributed", &f->plan_distributed,
                 "write the distributed mode's per-life configs and print them; run nothing");
  flags->AddBool("disc-only", &f->disc_only,
                 "MT-QWALE on the discriminator's reward alone (single_life.add_env_reward "
                 "off: the env reward, and the goal it encodes, left out; rows say "
                 "reward \"disc\")");
  flags->AddBool("screen", &f->screen,
                 "run the frozen prior over the grid's lives and write the ones it fails "
                 "(--hard-lives)");
  flags->AddString("hard-lives", &f->hard_lives,
                   "--screen's output (default PRIOR_DIR/hard_lives.jsonl)");
  flags->AddString("lives", &f->lives,
                   "run the lives of this hard-life file (a screen's) instead of the grid");
  flags->AddInt("frozen-salt", &f->frozen_salt,
                "MT-SAC frozen's action noise off the screen's stream (single_life."
                "frozen_action_salt; rows say action_salt)");
  flags->AddString("precision", &f->precision,
                   "the learners' products: fp32, bf16 (AVX512_BF16 and libdnnl2) or auto "
                   "(single_life.precision; rows say precision)");
  flags->AddInt("per-task", &f->per_task, "with --lives: the first N lives of each task");
  flags->AddString("shard", &f->shard,
                   "I/N: run every N-th life from the I-th, rows to "
                   "results/lives-I-of-N.jsonl");
  flags->AddInt("progress-every", &f->progress_every,
                "log a life's progress every N steps (0 = never; default 10000)");
}

int Run(const Flags& f, mtq::ProcessContext& ctx) {
  mtq::config::RunConfig cfg = ctx.config();
  auto* slc = cfg.mutable_single_life();
  ApplyOverrides(f, slc);
  const std::vector<std::string> tasks = TasksOf(f, cfg);
  std::vector<mtq::storage::Method> methods = MethodsOf(f, *slc);
  const std::vector<bool> maskings = MaskingsOf(f);
  int shard = 0, shards = 1;
  if (!f.shard.empty() && !sl::ParseShard(f.shard, &shard, &shards))
    throw mtq::FlagError("--shard: '" + f.shard + "' is not I/N with 0 <= I < N");
  if (f.screen && slc->frozen_action_salt() != 0)
    throw mtq::FlagError(
        "--screen runs the frozen prior on the screen's own action stream: no "
        "--frozen-salt or single_life.frozen_action_salt");
  if (f.screen && (f.plan_distributed || !f.lives.empty()))
    throw mtq::FlagError(
        "--screen runs the frozen prior over a grid: not with --plan-distributed or --lives");
  std::string prior_dir = !f.prior_dir.empty()       ? f.prior_dir
                          : slc->prior_dir().empty() ? "deploy/prior"
                                                     : slc->prior_dir();
  prior_dir = mtq::ResolveRepoPath(prior_dir);
  spdlog::info("prior {}", prior_dir);
  const sl::Prior prior = sl::LoadPrior(prior_dir);
  spdlog::info("prior {}: {} transitions, Q range [{}, {}], update {}", prior.checksum,
               prior.data.size, prior.q_min, prior.q_max, prior.checkpoint.update_step());
  const std::vector<sl::LifeSpec> lives =
      f.lives.empty() ? sl::GridLives(tasks, slc->trials_per_task(), cfg.seed(), maskings)
                      : HardLivesOf(f, prior, prior_dir, tasks, maskings, slc);
  if (f.screen) {
    methods = {SL::MT_SAC_FROZEN};
    // A screen keeps the layout and the end of each life, not its path.
    slc->set_trajectory_stride(static_cast<uint32_t>(
        std::min<uint64_t>(slc->max_steps(), std::numeric_limits<uint32_t>::max())));
  }

  sl::ProtocolRun run;
  run.config = cfg;
  run.lives = lives;
  run.methods = methods;
  run.prior = &prior;
  run.prior_dir = prior_dir;
  run.run_dir = ctx.run_dir();
  run.shard = shard;
  run.shards = shards;
  run.screen = f.screen;
  run.hard_lives =
      f.hard_lives.empty() ? (fs::path(prior_dir) / "hard_lives.jsonl").string() : f.hard_lives;
  run.plan_distributed = f.plan_distributed;
  run.progress_every = f.progress_every > 0 ? static_cast<int>(f.progress_every) : 0;
  return sl::RunProtocol(run, std::cout);
}

}  // namespace

int main(int argc, char** argv) {
  Flags flags;
  return mtq::RunProcess(
      argc, argv, "single-life", "Single-life experiments (in-process, lockstep).",
      [&](mtq::ProcessContext& ctx) { return Run(flags, ctx); },
      [&](mtq::FlagParser* parser) { AddFlags(&flags, parser); });
}
