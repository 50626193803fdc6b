// The learner process: MT-SAC updates on batches prefetched from the replay
// server; publishes the policy every K updates with a monotonically
// increasing version; checkpoints atomically every N updates or T seconds and
// at shutdown; resumes from the newest valid checkpoint in the run folder.
#ifndef MTQ_LEARNER_LEARNER_SERVICE_H_
#define MTQ_LEARNER_LEARNER_SERVICE_H_

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>

#include "core/batch_source.h"
#include "core/dds.h"
#include "core/metrics.h"
#include "core/process.h"
#include "core/sample_client.h"
#include "idl/config.pb.h"
#include "rl/checkpointer.h"
#include "rl/qwale.h"
#include "rl/sac.h"

namespace mtq::learner {

// The share of a batch drawn from the demo table at an update step: 1 during
// the warm start, then demo_share decayed linearly to demo_share_final.
float DemoShare(const config::LearnerConfig& lc, uint64_t update_step);

class LearnerService {
 public:
  // samples: where batches come from; nullptr = the replay server over DDS
  // (a dds::SampleClient on this learner's participant).
  explicit LearnerService(ProcessContext& ctx, std::unique_ptr<BatchSource> samples = nullptr);
  ~LearnerService();
  // Until a stop (SIGINT/SIGTERM or Stop()); after max_updates it idles as "done".
  int Run();
  void Stop() { stop_ = true; }
  // Updates undone because they left a loss or the policy non-finite.
  uint64_t rollbacks() const { return rollbacks_.load(); }

 private:
  // The warm start or RL, and the batch's demo rows, for the next update at `step`.
  void MakeSac(ProcessContext& ctx);
  void ResumeOrInitialise(ProcessContext& ctx);
  void MakeSampleSource(ProcessContext& ctx, std::unique_ptr<BatchSource> samples);
  void MakeDiscriminatorReader(ProcessContext& ctx);
  void SetPhase(uint64_t step);
  void PublishPolicy();
  void SaveCheckpoint(const char* why);
  // Back to the newest checkpoint (or the run's start) after an update that
  // went non-finite; `what` says which value.
  void RollBack(const std::string& what);
  void WriteMetrics(const rl::UpdateStats& s, double updates_per_s);
  // learner.qwale_reward: installs the newest discriminator the reader left in
  // pending_disc_; false while none has arrived yet.
  bool RefreshDiscriminator();
  std::string Counters() const;
  bool Stopping() const { return StopRequested() || stop_.load(); }

  ProcessContext& ctx_;
  dds::Identity who_;
  std::unique_ptr<rl::MtSac> sac_;
  rl::Checkpointer checkpointer_;
  std::atomic<uint64_t> policy_version_{0};
  std::atomic<uint64_t> updates_{0};
  std::atomic<uint64_t> resumed_from_{0};
  std::atomic<double> updates_per_s_{0};
  std::atomic<uint64_t> rollbacks_{0};
  std::atomic<bool> stop_{false};
  uint64_t weights_seq_ = 0;
  bool phase_set_ = false, warm_start_ = false;  // the update thread's, like sac_
  uint32_t demo_rows_ = 0;
  MetricsFile metrics_;

  // The QWALE reward (learner.qwale_reward): the reader thread parks the
  // newest weights in pending_disc_; the update thread imports them into disc_.
  std::unique_ptr<rl::Discriminator> disc_;
  rl::EnvReward env_reward_ = rl::EnvReward::kNone;  // the life's method and add_env_reward
  std::mutex disc_mu_;
  std::unique_ptr<nn::NetParams> pending_disc_;  // guarded by disc_mu_
  uint64_t pending_disc_version_ = 0;            // guarded by disc_mu_
  std::atomic<uint64_t> disc_version_{0};        // the one disc_ holds
  std::atomic<uint64_t> disc_waits_{0};          // batches held back: no discriminator yet
  std::atomic<double> mean_train_reward_{0};
  DropTally disc_drops_{"discriminator weights"};

  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<wire::WeightsPubSubType>> policy_writer_;
  std::unique_ptr<BatchSource> samples_;
  std::unique_ptr<dds::Reader<wire::WeightsPubSubType>> disc_reader_;
  std::unique_ptr<dds::StatusReporter> status_;
};

}  // namespace mtq::learner

#endif  // MTQ_LEARNER_LEARNER_SERVICE_H_
