// The discriminator process: samples prior and online batches from the
// replay server, trains the QWALE discriminator D(s) (prior = 1 with weight
// task_weight * exp(q - b), online = 0) and publishes its weights on
// mtq/discriminator. With discriminator.prior_checkpoint (the distributed
// single life) it also follows mtq/life_transitions: b is the frozen prior critic's
// normalised Q of the newest online transition, and training starts once
// discriminator.min_online transitions have been seen.
#ifndef MTQ_DISCRIMINATOR_SERVICE_DISCRIMINATOR_SERVICE_H_
#define MTQ_DISCRIMINATOR_SERVICE_DISCRIMINATOR_SERVICE_H_

#include <atomic>
#include <map>
#include <memory>
#include <mutex>

#include "core/batch_source.h"
#include "core/dds.h"
#include "core/metrics.h"
#include "core/process.h"
#include "core/sample_client.h"
#include "rl/qwale.h"
#include "rl/sac.h"

namespace mtq::discriminator {

class DiscriminatorService {
 public:
  // prior, online: where its batches come from; nullptr = the replay
  // server's prior and online tables over DDS.
  explicit DiscriminatorService(ProcessContext& ctx, std::unique_ptr<BatchSource> prior = nullptr,
                                std::unique_ptr<BatchSource> online = nullptr);
  ~DiscriminatorService();
  int Run();  // until a stop (SIGINT/SIGTERM or Stop())
  void Stop() { stop_ = true; }

 private:
  void Publish();
  void OnTransitions(wire::TransitionBatch& w);
  // The baseline b for the next update (0 without a frozen critic).
  float Baseline();
  std::string Counters() const;
  bool Stopping() const { return StopRequested() || stop_.load(); }

  ProcessContext& ctx_;
  dds::Identity who_;
  std::unique_ptr<rl::Discriminator> disc_;
  std::atomic<uint64_t> updates_{0};
  std::atomic<uint64_t> version_{0};
  std::atomic<double> last_loss_{0};
  std::atomic<bool> stop_{false};
  uint64_t seq_ = 0;
  MetricsFile metrics_;

  // The distributed single life: frozen critic, its Q range, the newest
  // online transition (written by the transitions reader's thread).
  std::unique_ptr<rl::MtSac> frozen_;
  rl::QNormaliser norm_;       // the prior file's one range (its prior_q column)
  rl::TaskQNormaliser qnorm_;  // per-task ranges of the raw Q
  bool masked_ = false;        // env.mask_goal: Q recomputed on masked states
  std::mutex latest_mu_;
  Batch latest_;                           // guarded by latest_mu_: 1 item
  bool have_latest_ = false;               // guarded by latest_mu_
  std::map<uint32_t, uint64_t> next_seq_;  // guarded by latest_mu_: actor -> next unseen seq
  std::atomic<uint64_t> online_seen_{0};   // distinct online transitions of the life task
  std::atomic<double> last_baseline_{0};
  uint64_t life_updates_ = 0;  // updates since min_online was reached
  Batch baseline_input_;       // the update thread's copy of latest_
  std::vector<float> q1_;
  DropTally transition_drops_{"transitions"};

  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<wire::WeightsPubSubType>> writer_;
  std::unique_ptr<BatchSource> prior_;
  std::unique_ptr<BatchSource> online_;
  std::unique_ptr<dds::Reader<wire::TransitionBatchPubSubType>> transitions_;
  std::unique_ptr<dds::StatusReporter> status_;
};

}  // namespace mtq::discriminator

#endif  // MTQ_DISCRIMINATOR_SERVICE_DISCRIMINATOR_SERVICE_H_
