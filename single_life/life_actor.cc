#include "single_life/life_actor.h"

#include <algorithm>
#include <chrono>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "core/config.h"
#include "core/json.h"
#include "single_life/life.h"
#include "storage/life_result.h"

namespace mtq::single_life {

namespace fs = std::filesystem;

LifeActorService::LifeActorService(ProcessContext& ctx)
    : ctx_(ctx),
      who_{ctx.config().run_id(), "actor", ctx.id()},
      rng_(ctx.config().seed() * 1000003 + ctx.id()) {
  const auto& cfg = ctx.config();
  if (!cfg.actor().single_life()) {
    ctx.loaded.Fail("actor.single_life",
                    "mtq-life-actor runs a single life; training actors are mtq-actor");
  }
  if (cfg.env().tasks_size() != 1) {
    ctx.loaded.Fail("env.tasks", "a single life needs exactly one task, got " +
                                     std::to_string(cfg.env().tasks_size()));
  }
  if (cfg.single_life().methods_size() != 1) {
    ctx.loaded.Fail("single_life.methods",
                    "a single life needs exactly one method (the life's, for its result row)");
  }
  const int actors = RoleCount(cfg.cluster(), "actor");
  if (actors > 1) {
    ctx.loaded.Fail("cluster.process",
                    "a single life has one actor process, not " + std::to_string(actors));
  }
  if (cfg.actor().expert_episodes() > 0 || cfg.actor().random_steps() > 0 ||
      cfg.actor().max_env_steps() > 0) {
    ctx.loaded.Fail("actor",
                    "a single life takes no expert_episodes, random_steps or max_env_steps (its "
                    "limit is single_life.max_steps)");
  }
  const std::string& name = cfg.env().tasks(0);
  if (tasks::TaskId(name) < 0 || tasks::TaskId(name) >= static_cast<int>(cfg.sac().num_tasks())) {
    ctx.loaded.Fail("env.tasks", "task '" + name +
                                     "' is unknown or its id is not below sac.num_tasks " +
                                     std::to_string(cfg.sac().num_tasks()));
  }
  task_ = tasks::MakeTask(name, LifeTaskOptions(cfg));

  participant_ = std::make_unique<dds::Participant>(cfg.dds());
  inputs_ = std::make_unique<acting::ActingInputs>(*participant_, who_);
  transitions_ = acting::TransitionsChannel(*participant_, dds::kTransitionsTopic);
  publisher_ = std::make_unique<acting::TransitionPublisher>(
      transitions_.get(), acting::ActorPublisherOptions(who_, cfg.actor(), ctx.run_dir()),
      acting::PublisherHooks{[this] { return Stopping(); },
                             [this] { return inputs_->policy().version(); },
                             [this](const char* state) { status_->SetState(state); },
                             /*while_held=*/nullptr});  // a single life acts in its world only
  if (RoleCount(cfg.cluster(), "discriminator") > 0) {
    life_channel_ = acting::TransitionsChannel(*participant_, dds::kLifeTransitionsTopic);
    publisher_->set_copy(life_channel_.get());
  }
  status_ =
      std::make_unique<dds::StatusReporter>(*participant_, who_, [this] { return Counters(); });
}

LifeActorService::~LifeActorService() { status_.reset(); }

std::string LifeActorService::Counters() const {
  Json j = publisher_->CountersJson();
  j["env_steps"] = env_steps_.load();
  j["policy_version"] = inputs_->policy().version();
  j["dropped"] = inputs_->DropsJson();
  return JsonText(j);
}

int LifeActorService::Run() {
  const auto& cfg = ctx_.config();
  const auto& sl = cfg.single_life();
  const int task_id = task_->id();
  const auto t0 = std::chrono::steady_clock::now();
  status_->SetState("running");
  publisher_->WaitForReplay();
  // The discriminator counts the online transitions from the first one on.
  while (life_channel_ != nullptr && life_channel_->matched() == 0 && !Stopping()) {
    status_->SetState("waiting");
    life_channel_->WaitForMatch(1, std::chrono::milliseconds(200));
  }
  // The life starts with the prior policy: never act before the learner's first.
  while (inputs_->policy().version() == 0 && !Stopping()) {
    status_->SetState("waiting");
    SleepOrStop(50);
  }
  status_->SetState("running");
  task_->Reset(sl.trial_seed());
  storage::LifeResult res = storage::BeginLife(*task_, sl.methods(0), cfg.env().mask_goal(),
                                               sl.trial_seed(), sl.novelty());
  // DistributedLifeConfig set the prior's scale; the learner trains at it.
  res.reward_scale = sl.reward_scale();
  res.reward = storage::RewardName(sl.methods(0), sl.add_env_reward());
  res.max_steps = sl.max_steps();
  // The learner's products: bf16 only when asked for by name (auto is fp32).
  res.precision = cfg.learner().gemm() == "onednn-bf16" ? "bf16" : "fp32";
  const uint32_t stride = std::max<uint32_t>(1, sl.trajectory_stride());
  spdlog::info(
      "single life: {} seed {} method {}, object at ({:.3f}, {:.3f}, {:.3f}), up to {} steps",
      res.task, res.seed, storage::MethodName(res.method), res.object[0], res.object[1],
      res.object[2], sl.max_steps());
  uint64_t step = 0;
  bool stopped = false;
  while (step < sl.max_steps()) {
    if (Stopping()) {
      stopped = true;
      break;
    }
    const tasks::Observation obs = task_->observation();
    const std::shared_ptr<rl::Policy> policy = inputs_->policy().Get(nullptr);
    const auto act = policy->Act(obs.data(), task_id, /*deterministic=*/false, rng_);
    const tasks::Action a{act[0], act[1], act[2], act[3]};
    const tasks::StepResult r = task_->Step(a);
    ++step;
    env_steps_ = step;
    // QWALE's biased update: every k-th online transition stored as terminal.
    const bool biased = sl.biased_update_interval() > 0 && step % sl.biased_update_interval() == 0;
    publisher_->Add(obs.data(), a.data(), r.reward, task_->observation().data(), biased, task_id);
    if (step % stride == 0) storage::RecordTcp(*task_, &res);
    if (r.success) res.success = true;
    if (r.unstable) res.unstable = true;
    if (r.success || r.unstable || r.truncated) break;
  }
  if (step % stride != 0) storage::RecordTcp(*task_, &res);
  res.steps = step;
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (stopped) {
    spdlog::warn("single life stopped after {} steps: no result row", step);
  } else {
    const fs::path dir = fs::path(ctx_.run_dir()) / "results";
    fs::create_directories(dir);
    const std::string error =
        storage::AppendResultLine((dir / "lives.jsonl").string(), storage::ResultJson(res));
    if (!error.empty()) throw std::runtime_error(error);
    spdlog::info("single life over: success {} after {} steps ({:.0f} s, policy version {})",
                 res.success, step, res.wall_s, inputs_->policy().version());
  }
  publisher_->Publish();  // after the row: a stalled learner cannot hold the result back
  status_->SetState(stopped ? "stopped" : "done");
  publisher_->WaitAcknowledged(std::chrono::seconds(2));
  return 0;
}

}  // namespace mtq::single_life
