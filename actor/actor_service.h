// The actor process: runs task environments with the latest policy it has
// received on mtq/policy and publishes transitions in batches on
// mtq/transitions; reports every episode on mtq/metrics and in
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

#include "actor/episode_counters.h"
#include "core/batch.h"
#include "core/dds.h"
#include "core/metrics.h"
#include "core/process.h"
#include "core/wire_codec.h"
#include "rl/sac.h"
#include "storage/batch_log.h"
#include "storage/life_result.h"
#include "tasks/task.h"

namespace mtq::actor {

// The expert-mixing schedule of the seed's code: at episode i of n, the
// scripted action is taken with probability p_start * (n - i) / n.
float ExpertProbability(float p_start, uint32_t n, uint32_t episode);

// Holds the newest policy; readers act with whatever is current (and keep the
// last one when the learner goes away).
class PolicySlot {
 public:
  // Returns false (and counts the drop) for stale or invalid weights.
  bool Offer(const wire::Weights& w, DropTally* drops);
  std::shared_ptr<rl::Policy> Get(uint64_t* version) const;
  uint64_t version() const;

 private:
  mutable std::mutex mu_;
  std::shared_ptr<rl::Policy> policy_;  // guarded by mu_
  uint64_t version_ = 0;                // guarded by mu_
};

class ActorService {
 public:
  explicit ActorService(ProcessContext& ctx);
  ~ActorService();
  int Run();  // until stop, a stop control or actor.max_env_steps (or the life's end)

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
  };
  // actor.single_life: one life of envs_[0] with the policy from the learner
  // (the prior, then online updates), written to results/lives.jsonl.
  int RunLife();
  void StartEpisode(Env* env);
  void StepEnv(Env* env);
  // Appends one transition to the pending batch (publishing a full batch).
  void AddTransition(const tasks::Observation& obs, const tasks::Action& a, float reward,
                     const tasks::Observation& next, bool terminal, int task_id);
  void EndEpisode(Env* env, const tasks::StepResult& r);
  // Reads the counters an earlier run left in actor_log/ (none: all at 0).
  void RestoreEpisodeCounters();
  // Writes every env's counters as they stand between episodes (`finished`
  // has just ended one; the others are mid-episode and will redo theirs).
  // nullptr: max_env_steps is spent, nothing is redone, every step counts.
  void SaveEpisodeCounters(const Env* finished);
  // A stop was asked: SIGINT/SIGTERM, or a stop control on mtq/control.
  bool Stopping() const { return StopRequested() || stop_.load(); }
  void Publish();
  void WaitForReplay();  // pauses acting while no replay server is matched
  // Writes one batch, blocking under flow control; false only when stopping.
  bool WriteBatch(wire::TransitionBatch& w);
  // A replay server (re)joined: resend the recent batches it may lack.
  // False when a stop cut it short (nothing newer may be written then).
  bool ResendRecent();
  // At the end: waits for the replay server to acknowledge the written
  // batches while it is matched: 10 s at most, or (wait_all) 10 min or until
  // a stop is asked.
  void DrainWriter(bool wait_all);
  std::string Counters() const;

  ProcessContext& ctx_;
  dds::Identity who_;
  std::vector<Env> envs_;
  std::mt19937_64 rng_;
  Batch pending_;
  int pending_n_ = 0;
  bool pending_logged_ = false;  // pending_ is in the durable log already
  uint64_t next_transition_seq_ = 0;
  uint64_t batch_seq_ = 0;
  // The last kResendBatches batches written, oldest first: what a restarted
  // replay server may have lost (its reader queue and unflushed WAL tail).
  static constexpr size_t kResendBatches = 256;
  std::deque<wire::TransitionBatch> recent_;
  int seen_matches_ = 0;
  // actor.durable_log: recent_ outlives the process. Batches recovered from
  // an earlier run are resent at the first match too, before any new batch
  // (a new one would raise the server's high-water mark above them).
  std::unique_ptr<storage::BatchLog> log_;
  bool resend_recovered_ = false;
  uint64_t log_recovered_ = 0;  // set before the status thread starts
  std::atomic<uint64_t> resent_{0};
  uint64_t metric_seq_ = 0;
  // EpisodeCountersPath; empty in a single life, which has one episode.
  std::string episode_counters_path_;
  std::vector<EpisodeCounter> other_task_counters_;  // saved tasks this run lacks
  bool counters_warned_ = false;

  std::atomic<uint64_t> env_steps_{0};
  std::atomic<uint64_t> episodes_{0};
  std::atomic<uint64_t> batches_sent_{0};
  std::atomic<uint64_t> transitions_sent_{0};  // in batches write() accepted
  std::atomic<uint64_t> write_waits_{0};
  std::atomic<double> steps_per_s_{0};
  std::atomic<bool> stop_{false};
  PolicySlot policy_;
  DropTally drops_{"weights/control"};
  MetricsFile metrics_;

  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<wire::TransitionBatchPubSubType>> transitions_;
  // actor.single_life with a discriminator in the cluster: the same batches
  // on mtq/life_transitions.
  std::unique_ptr<dds::Writer<wire::TransitionBatchPubSubType>> life_writer_;
  std::atomic<uint64_t> life_write_failures_{0};
  std::unique_ptr<dds::Writer<wire::MetricPubSubType>> metrics_writer_;
  std::unique_ptr<dds::Reader<wire::WeightsPubSubType>> policy_reader_;
  std::unique_ptr<dds::Reader<wire::ControlPubSubType>> control_reader_;
  std::unique_ptr<dds::StatusReporter> status_;
};

}  // namespace mtq::actor

#endif  // MTQ_ACTOR_ACTOR_SERVICE_H_
