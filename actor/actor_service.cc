#include "actor/actor_service.h"

#include <algorithm>
#include <chrono>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "core/atomic_file.h"
#include "core/config.h"
#include "core/json.h"

namespace mtq::actor {

namespace fs = std::filesystem;

float ExpertProbability(float p_start, uint32_t n, uint32_t episode) {
  if (n == 0 || episode >= n) return 0.f;
  return p_start * static_cast<float>(n - episode) / static_cast<float>(n);
}

ActorService::ActorService(ProcessContext& ctx)
    : ctx_(ctx),
      who_{ctx.config().run_id(), "actor", ctx.id()},
      rng_(ctx.config().seed() * 1000003 + ctx.id()),
      metrics_(ctx.run_dir(), "actor", ctx.id()) {
  const auto& cfg = ctx.config();
  // Tasks: this actor's subset from the cluster layout, else env.tasks, else the seven.
  std::vector<std::string> names(cfg.env().tasks().begin(), cfg.env().tasks().end());
  for (const auto& p : cfg.cluster().process()) {
    if (p.role() == "actor" && p.id() == ctx.id() && p.tasks_size() > 0) {
      names.assign(p.tasks().begin(), p.tasks().end());
    }
  }
  if (names.empty()) names = tasks::MtQwaleTasks();
  tasks::TaskOptions options = tasks::OptionsFromConfig(cfg.env());
  if (cfg.actor().single_life()) {
    ctx.loaded.Fail("actor.single_life",
                    "a single life's acting process is mtq-life-actor (single_life/), not "
                    "mtq-actor");
  }
  for (const std::string& name : names) {
    if (tasks::TaskId(name) < 0 || tasks::TaskId(name) >= static_cast<int>(cfg.sac().num_tasks())) {
      ctx.loaded.Fail("env.tasks", "task '" + name +
                                       "' is unknown or its id is not below sac.num_tasks " +
                                       std::to_string(cfg.sac().num_tasks()));
    }
    Env env;
    env.task = tasks::MakeTask(name, options);
    env.expert = tasks::MakeScriptedPolicy(name);
    env.task_id = env.task->id();
    envs_.push_back(std::move(env));
    Env held;
    held.task = tasks::MakeTask(name, options);
    held.task_id = held.task->id();
    held_envs_.push_back(std::move(held));
  }
  RestoreEpisodeCounters();
  participant_ = std::make_unique<dds::Participant>(cfg.dds());
  inputs_ = std::make_unique<acting::ActingInputs>(*participant_, who_);
  transitions_ = acting::TransitionsChannel(*participant_, dds::kTransitionsTopic);
  publisher_ = std::make_unique<acting::TransitionPublisher>(
      transitions_.get(), acting::ActorPublisherOptions(who_, cfg.actor(), ctx.run_dir()),
      acting::PublisherHooks{[this] { return Stopping(); },
                             [this] { return inputs_->policy().version(); },
                             [this](const char* state) { status_->SetState(state); },
                             [this] { EvaluateWhileHeld(); }});
  metrics_writer_ = std::make_unique<dds::Writer<wire::MetricPubSubType>>(
      *participant_, dds::kMetricsTopic, "metrics_writer");
  status_ =
      std::make_unique<dds::StatusReporter>(*participant_, who_, [this] { return Counters(); });
}

ActorService::~ActorService() { status_.reset(); }

std::string ActorService::Counters() const {
  Json j = publisher_->CountersJson();
  j["env_steps"] = env_steps_.load();
  j["episodes"] = episodes_.load();
  j["policy_version"] = inputs_->policy().version();
  j["steps_per_s"] = steps_per_s_.load();
  j["held_eval_episodes"] = held_episodes_.load();
  j["envs"] = envs_.size();
  j["dropped"] = inputs_->DropsJson();
  return JsonText(j);
}

void ActorService::Env::BeginEpisode(uint64_t seed) {
  task->Reset(seed);
  ep_return = 0;
  ep_success = false;
  ep_first_success = -1;
}

void ActorService::Env::Record(const tasks::StepResult& r) {
  ep_return += r.reward;
  if (r.success && !ep_success) {
    ep_success = true;
    ep_first_success = task->steps();
  }
}

uint64_t ActorService::NextEpisodeSeed(Env* env, uint64_t stream) {
  return ctx_.config().seed() * 7919 + ctx_.id() * 104729 + env->task_id * 15485863ull + stream +
         env->seed_counter++;
}

void ActorService::StartEpisode(Env* env) {
  const auto& acfg = ctx_.config().actor();
  env->eval_episode = acfg.eval_every_episodes() > 0 && env->episodes > 0 &&
                      env->episodes % (acfg.eval_every_episodes() + 1) == 0;
  const float p = ExpertProbability(acfg.expert_p_start(), acfg.expert_episodes(), env->episodes);
  env->expert_episode = !env->eval_episode && std::uniform_real_distribution<float>(0, 1)(rng_) < p;
  env->BeginEpisode(NextEpisodeSeed(env, 0));
  env->expert->Reset();
}

void ActorService::StepEnv(Env* env) {
  const tasks::Observation obs = env->task->observation();
  tasks::Action a{};
  uint64_t version = 0;
  std::shared_ptr<rl::Policy> policy = inputs_->policy().Get(&version);
  const bool random_phase = env_steps_.load() < ctx_.config().actor().random_steps();
  if (env->expert_episode) {
    a = env->expert->Act(obs);
  } else if (policy != nullptr && !random_phase) {
    a = policy->Act(obs.data(), env->task_id, env->eval_episode, rng_);
  } else {
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    for (float& x : a) x = u(rng_);
  }
  const tasks::StepResult r = env->task->Step(a);
  env->Record(r);
  if (!env->eval_episode) {
    // Time limits and instabilities are not terminal states.
    publisher_->Add(obs.data(), a.data(), r.reward, env->task->observation().data(), false,
                    env->task_id);
    ++env_steps_;
  }
  if (r.truncated) EndEpisode(env, r);
}

void ActorService::EndEpisode(Env* env, const tasks::StepResult& r) {
  ++env->episodes;
  ++episodes_;
  // Before the metrics row: a kill between the two leaves a gap in the
  // episode indices, never the same index twice.
  SaveEpisodeCounters(env);
  WriteEpisodeRow(*env, r, /*held=*/false);
  StartEpisode(env);
}

void ActorService::WriteEpisodeRow(const Env& env, const tasks::StepResult& r, bool held) {
  const bool eval = held || env.eval_episode;
  const std::string json = JsonText(Json{{"t", dds::NowNs() * 1e-9},
                                         {"actor", who_.id},
                                         {"task", env.task->name()},
                                         {"task_id", env.task_id},
                                         {"episode", env.episodes},
                                         {"eval", eval},
                                         {"held", held},
                                         {"expert", env.expert_episode},
                                         {"return", env.ep_return},
                                         {"length", env.task->steps()},
                                         {"success", env.ep_success},
                                         {"first_success_step", env.ep_first_success},
                                         {"unstable", r.unstable},
                                         {"policy_version", inputs_->policy().version()},
                                         {"env_steps", env_steps_.load()}});
  metrics_.Write(json);
  wire::Metric m;
  dds::FillHeader(who_, ++metric_seq_, inputs_->policy().version(), &m.header());
  m.name(eval ? "eval_episode" : "episode");
  m.json(json);
  metrics_writer_->Write(m);
}

void ActorService::EvaluateWhileHeld() {
  if (ctx_.config().actor().eval_every_episodes() == 0 || held_envs_.empty()) return;
  uint64_t version = 0;
  const std::shared_ptr<rl::Policy> policy = inputs_->policy().Get(&version);
  if (policy == nullptr) return;
  Env& env = held_envs_[next_held_++ % held_envs_.size()];
  ++env.episodes;
  env.BeginEpisode(NextEpisodeSeed(&env, /*stream=*/1ull << 40));
  tasks::StepResult r{};
  do {
    const tasks::Observation obs = env.task->observation();
    const auto a = policy->Act(obs.data(), env.task_id, /*deterministic=*/true, rng_);
    r = env.task->Step({a[0], a[1], a[2], a[3]});
    env.Record(r);
  } while (!r.truncated && !Stopping());
  if (!r.truncated) return;  // stopped mid-episode: no row
  ++held_episodes_;
  WriteEpisodeRow(env, r, /*held=*/true);
}

void ActorService::RestoreEpisodeCounters() {
  const auto& cfg = ctx_.config();
  episode_counters_path_ = EpisodeCountersPath(ctx_.run_dir(), ctx_.id());
  const std::string counters_dir = fs::path(episode_counters_path_).parent_path().string();
  std::error_code ec;
  fs::create_directories(counters_dir, ec);  // once here, not at every episode end
  RemoveAbandonedTempFiles(counters_dir);
  std::string error;
  const auto saved = ReadEpisodeCounters(episode_counters_path_, &error);
  if (!error.empty()) spdlog::warn("{}; episode counters start at 0", error);
  std::string restored;
  uint64_t restored_episodes = 0;
  for (const EpisodeCounter& c : saved.tasks) {
    auto env = std::find_if(envs_.begin(), envs_.end(),
                            [&](const Env& e) { return e.task_id == c.task_id; });
    if (env == envs_.end()) {
      other_task_counters_.push_back(c);  // kept for a later run that has the task again
      continue;
    }
    env->episodes = c.episodes;
    env->seed_counter = c.seed_counter;
    restored_episodes += c.episodes;
    restored += (restored.empty() ? "" : ", ") + env->task->name() + " at episode " +
                std::to_string(c.episodes);
  }
  // random_steps and max_env_steps count over the run folder, as the
  // learner's max_updates does: the next leg goes on, not over.
  env_steps_ = saved.env_steps;
  if (!restored.empty()) {
    spdlog::info("episode counters of an earlier run: {}, {} env steps (from {})", restored,
                 saved.env_steps, episode_counters_path_);
    // A fresh stream: the same seed would replay the first run's expert
    // draws and action noise.
    rng_.seed(cfg.seed() * 1000003 + ctx_.id() + restored_episodes * 0x9E3779B97F4A7C15ull);
  }
}

void ActorService::SaveEpisodeCounters(const Env* finished) {
  if (episode_counters_path_.empty()) return;
  std::vector<EnvProgress> progress;
  for (const Env& e : envs_) {
    progress.push_back({e.task_id, e.episodes, e.seed_counter,
                        static_cast<uint64_t>(e.task->steps()), e.eval_episode});
  }
  EpisodeCounters counters = CountersBetweenEpisodes(
      env_steps_.load(), progress,
      finished == nullptr ? kBudgetSpent : static_cast<int>(finished - envs_.data()));
  counters.tasks.insert(counters.tasks.end(), other_task_counters_.begin(),
                        other_task_counters_.end());
  const std::string error = WriteEpisodeCounters(episode_counters_path_, counters);
  if (!error.empty() && !counters_warned_) {
    spdlog::warn("episode counters not saved (warned once): {}", error);
    counters_warned_ = true;
  }
}

int ActorService::Run() {
  for (Env& env : envs_) StartEpisode(&env);
  status_->SetState("running");
  publisher_->WaitForReplay();
  // An earlier run's logged batches go out now, not with the first new one:
  // a restarted actor may have no new one (max_env_steps already reached).
  publisher_->ResendRecoveredIfMatched();
  spdlog::info("acting on {} tasks", envs_.size());
  const uint64_t max_steps = ctx_.config().actor().max_env_steps();
  auto t0 = std::chrono::steady_clock::now();
  uint64_t steps0 = env_steps_.load();  // a restarted actor's count starts where it stood
  // Checked before stepping: a restarted actor may have reached it already.
  const auto reached = [&] { return max_steps > 0 && env_steps_.load() >= max_steps; };
  while (!Stopping() && !reached()) {
    for (Env& env : envs_) {
      if (Stopping()) break;  // a blocked write returned on it: the batch is still pending
      StepEnv(&env);
    }
    const auto now = std::chrono::steady_clock::now();
    const double dt = std::chrono::duration<double>(now - t0).count();
    if (dt > 2.0) {
      steps_per_s_ = (env_steps_.load() - steps0) / dt;
      steps0 = env_steps_.load();
      t0 = now;
    }
  }
  publisher_->Publish();
  const bool stopped = Stopping();
  // The budget's last steps were mid-episode in some envs: count them, or a
  // restart with the same budget would take them again.
  if (!stopped) SaveEpisodeCounters(nullptr);
  status_->SetState(stopped ? "stopped" : "done");
  publisher_->Drain(/*wait_all=*/!stopped);
  // The seqs for a loss count by coverage (bench/soak.py): this incarnation's.
  spdlog::info("stopping after {} env steps ({} transitions sent), {} episodes, seqs [{}, {})",
               env_steps_.load(), publisher_->transitions_sent(), episodes_.load(),
               publisher_->incarnation_first_seq(), publisher_->seq_end());
  return 0;
}

}  // namespace mtq::actor
