// The actor process: runs task environments with the latest policy it has
// received on mtq/policy (the acting loop) and hands the transitions to its
// TransitionPublisher (batches on mtq/transitions); reports every episode on mtq/metrics and in
// <run_dir>/metrics/actor-<id>.jsonl.
#ifndef MTQ_ACTOR_ACTOR_SERVICE_H_
#define MTQ_ACTOR_ACTOR_SERVICE_H_

#include <atomic>
#include <deque>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <vector>

#include "acting/acting_inputs.h"
#include "acting/transition_publisher.h"
#include "actor/episode_counters.h"
#include "core/batch.h"
#include "core/dds.h"
#include "core/metrics.h"
#include "core/process.h"
#include "core/wire_codec.h"
#include "rl/sac.h"
#include "tasks/task.h"

namespace mtq::actor {

// The expert-mixing schedule of the seed's code: at episode i of n, the
// scripted action is taken with probability p_start * (n - i) / n.
float ExpertProbability(float p_start, uint32_t n, uint32_t episode);

class ActorService {
 public:
  explicit ActorService(ProcessContext& ctx);
  ~ActorService();
  int Run();  // until stop, a stop control or actor.max_env_steps

 private:
  struct Env {
    std::unique_ptr<tasks::Task> task;
    std::unique_ptr<tasks::ScriptedPolicy> expert;
    int task_id = 0;
    uint32_t episodes = 0;
    uint64_t seed_counter = 0;
    float ep_return = 0;
    bool ep_success = false;
    int ep_first_success = -1;
    bool expert_episode = false;
    bool eval_episode = false;
    // The task reset with `seed` and the episode's tallies cleared.
    void BeginEpisode(uint64_t seed);
    // A step's reward and first success into the tallies.
    void Record(const tasks::StepResult& r);
  };
  // Each episode its own seed (distinct novelty layouts when novelty is on);
  // `stream` keeps the held evaluations' layouts apart from training's.
  uint64_t NextEpisodeSeed(Env* env, uint64_t stream);
  void StartEpisode(Env* env);
  // While the replay server holds this actor's inserts back (the learner's
  // warm start, a full samples-per-insert window): one evaluation episode of
  // the current policy on the next task, in an env of its own (the training
  // envs stay mid-episode). It makes no transition; its metrics row says
  // "held", so the progress and the curves show learning then too.
  void EvaluateWhileHeld();
  // The episode's metrics row (and its mtq/metrics sample).
  void WriteEpisodeRow(const Env& env, const tasks::StepResult& r, bool held);
  void StepEnv(Env* env);
  void EndEpisode(Env* env, const tasks::StepResult& r);
  // Reads the counters an earlier run left in actor_log/ (none: all at 0).
  void RestoreEpisodeCounters();
  // Writes every env's counters as they stand between episodes (`finished`
  // has just ended one; the others are mid-episode and will redo theirs).
  // nullptr: max_env_steps is spent, nothing is redone, every step counts.
  void SaveEpisodeCounters(const Env* finished);
  std::vector<Env> held_envs_;  // one per task, for EvaluateWhileHeld
  size_t next_held_ = 0;
  std::atomic<uint64_t> held_episodes_{0};
  // A stop was asked: SIGINT/SIGTERM, or a stop control on mtq/control.
  bool Stopping() const { return StopRequested() || (inputs_ && inputs_->stop_requested()); }
  std::string Counters() const;

  ProcessContext& ctx_;
  dds::Identity who_;
  std::vector<Env> envs_;
  std::mt19937_64 rng_;
  uint64_t metric_seq_ = 0;
  std::string episode_counters_path_;                // EpisodeCountersPath
  std::vector<EpisodeCounter> other_task_counters_;  // saved tasks this run lacks
  bool counters_warned_ = false;

  std::atomic<uint64_t> env_steps_{0};
  std::atomic<uint64_t> episodes_{0};
  std::atomic<double> steps_per_s_{0};
  MetricsFile metrics_;

  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<acting::ActingInputs> inputs_;  // the policy and stop commands
  // mtq/transitions; the publisher batches, logs and resends.
  std::unique_ptr<acting::DdsBatchChannel> transitions_;
  std::unique_ptr<acting::TransitionPublisher> publisher_;
  std::unique_ptr<dds::Writer<wire::MetricPubSubType>> metrics_writer_;
  std::unique_ptr<dds::StatusReporter> status_;
};

}  // namespace mtq::actor

#endif  // MTQ_ACTOR_ACTOR_SERVICE_H_
