// The actor's outgoing transitions: batching, the durable log, resending the
// recent batches when a replay server (re)joins, waiting under flow control,
// and draining at the end. The acting loop only Adds transitions; where the
// batches go is a BatchChannel (mtq/transitions in a cluster, memory in a
// test).
#ifndef MTQ_ACTING_TRANSITION_PUBLISHER_H_
#define MTQ_ACTING_TRANSITION_PUBLISHER_H_

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>

#include "core/batch.h"
#include "core/dds.h"
#include "core/json.h"
#include "idl/config.pb.h"
#include "storage/batch_log.h"

namespace mtq::acting {

class BatchChannel {
 public:
  virtual ~BatchChannel() = default;
  // Reliable readers matched now: replay servers (a best-effort monitor
  // stores nothing, and acting for it alone would push the batches out of
  // the resend window).
  virtual int replay_servers() const = 0;
  // Readers matched since creation; grows when one (re)joins.
  virtual int total_matches() const = 0;
  // False when the reader holds inserts back (flow control) or is gone.
  virtual bool Write(wire::TransitionBatch& w) = 0;
  // Returns when another reader (of any kind) matches, or after `timeout`.
  virtual void WaitForAnotherMatch(std::chrono::milliseconds timeout) = 0;
  // True once every written batch is acknowledged; false after `timeout`.
  virtual bool WaitAcknowledged(std::chrono::milliseconds timeout) = 0;
};

// mtq/transitions (or mtq/life_transitions) through a DDS writer.
class DdsBatchChannel : public BatchChannel {
 public:
  using WriterType = dds::Writer<wire::TransitionBatchPubSubType>;
  explicit DdsBatchChannel(std::unique_ptr<WriterType> writer) : writer_(std::move(writer)) {}
  int replay_servers() const override { return writer_->reliable_matched(); }
  int total_matches() const override { return writer_->total_matches(); }
  bool Write(wire::TransitionBatch& w) override { return writer_->Write(w); }
  void WaitForAnotherMatch(std::chrono::milliseconds timeout) override {
    writer_->WaitForMatch(writer_->matched() + 1, timeout);
  }
  bool WaitAcknowledged(std::chrono::milliseconds timeout) override;
  int matched() const { return writer_->matched(); }
  void WaitForMatch(int n, std::chrono::milliseconds timeout) { writer_->WaitForMatch(n, timeout); }

 private:
  std::unique_ptr<WriterType> writer_;
};

// A channel on `topic` (mtq/transitions, mtq/life_transitions) through a
// transitions_writer of `participant`.
std::unique_ptr<DdsBatchChannel> TransitionsChannel(dds::Participant& participant,
                                                    const char* topic);

// <run_dir>/actor_log/actor-<id>: an actor's durable batch log.
std::string ActorLogDir(const std::string& run_dir, uint32_t actor_id);

struct PublisherOptions {
  dds::Identity who;
  int batch_size = 50;     // transitions per batch (actor.transitions_per_message)
  std::string log_dir;     // the durable log's folder; empty: none
  uint64_t first_seq = 0;  // RestartSafeSeqBase(): above an earlier run's
};

// An actor process's options: its identity, actor.transitions_per_message, a
// restart-safe first seq, and with actor.durable_log its log folder in run_dir.
PublisherOptions ActorPublisherOptions(const dds::Identity& who, const config::ActorConfig& actor,
                                       const std::string& run_dir);

// What the acting side lends the publisher.
struct PublisherHooks {
  std::function<bool()> stopping;              // a stop was asked
  std::function<uint64_t()> policy_version;    // for the batch headers
  std::function<void(const char*)> set_state;  // "waiting" while no replay server
  // Called after each write the replay server held back (flow control), with
  // the batch still pending: time the caller may use for work that makes no
  // transition (the actor's evaluation episodes). Optional.
  std::function<void()> while_held;
};

class TransitionPublisher {
 public:
  // The last kResendBatches batches written: what a restarted replay server
  // may have lost (its reader queue and unflushed WAL tail).
  static constexpr size_t kResendBatches = 256;

  // Recovers the durable log (options.log_dir) when there is one: its batches
  // are resent at the first match, before any new one.
  TransitionPublisher(BatchChannel* channel, PublisherOptions options, PublisherHooks hooks);

  // A channel that gets a copy of every published batch and never holds
  // the actor back (a single life's discriminator); failures are counted.
  void set_copy(BatchChannel* copy) { copy_ = copy; }

  // Appends one transition; a full batch is published at once (blocking
  // under flow control or without a replay server, until a stop).
  void Add(const float* obs, const float* action, float reward, const float* next_obs,
           bool terminal, int task);
  // Publishes the pending, partly filled batch.
  void Publish();
  // Pauses while no replay server is matched (until a stop).
  void WaitForReplay();
  // An earlier run's logged batches go out now, when a server is matched: a
  // restarted actor may have no new batch to carry them.
  void ResendRecoveredIfMatched();
  // At the end: waits for the replay server to acknowledge the written
  // batches while it is matched: 10 s at most, or (wait_all) 10 min or until
  // a stop is asked.
  void Drain(bool wait_all);
  bool WaitAcknowledged(std::chrono::milliseconds timeout) {
    return channel_->WaitAcknowledged(timeout);
  }

  uint64_t batches_sent() const { return batches_sent_.load(); }
  uint64_t transitions_sent() const { return transitions_sent_.load(); }  // in accepted batches
  uint64_t write_waits() const { return write_waits_.load(); }
  uint64_t resent() const { return resent_.load(); }
  uint64_t log_recovered() const { return log_recovered_; }
  uint64_t copy_failures() const { return copy_failures_.load(); }
  int pending() const { return pending_n_; }
  // This incarnation's transition seqs: [incarnation_first_seq, seq_end)
  // were numbered into batches that were logged or sent (the replay server
  // counts its gaps against them).
  uint64_t incarnation_first_seq() const { return incarnation_first_seq_; }
  uint64_t seq_end() const { return seq_end_.load(); }
  // The counters above for the acting process's status.
  Json CountersJson() const;

 private:
  bool Stopping() const { return hooks_.stopping(); }
  // Writes one batch, blocking under flow control; false only when stopping.
  bool WriteBatch(wire::TransitionBatch& w);
  // A replay server (re)joined: resend the recent batches it may lack.
  // False when a stop cut it short (nothing newer may be written then).
  bool ResendRecent();

  BatchChannel* channel_;
  BatchChannel* copy_ = nullptr;
  PublisherOptions options_;
  PublisherHooks hooks_;
  Batch pending_;
  int pending_n_ = 0;
  bool pending_logged_ = false;  // pending_ is in the durable log already
  uint64_t next_transition_seq_ = 0;
  uint64_t incarnation_first_seq_ = 0;
  std::atomic<uint64_t> seq_end_{0};
  uint64_t batch_seq_ = 0;
  std::deque<wire::TransitionBatch> recent_;
  int seen_matches_ = 0;
  std::unique_ptr<storage::BatchLog> log_;
  bool resend_recovered_ = false;
  uint64_t log_recovered_ = 0;
  std::atomic<uint64_t> batches_sent_{0};
  std::atomic<uint64_t> transitions_sent_{0};
  std::atomic<uint64_t> write_waits_{0};
  std::atomic<uint64_t> resent_{0};
  std::atomic<uint64_t> copy_failures_{0};
};

}  // namespace mtq::acting

#endif  // MTQ_ACTING_TRANSITION_PUBLISHER_H_
