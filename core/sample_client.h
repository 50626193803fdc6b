// Client side of the replay server's sample request/reply topics. Keeps
// `depth` requests in flight (prefetch), so a consumer never waits on the
// network when the server has data; re-asks when a request went unanswered
// (e.g. the replay server restarted and lost it).
#ifndef MTQ_CORE_SAMPLE_CLIENT_H_
#define MTQ_CORE_SAMPLE_CLIENT_H_

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "core/batch.h"
#include "core/batch_source.h"
#include "core/dds.h"
#include "core/wire_codec.h"

namespace mtq::dds {

// A reply's batch, checked as every value from the network is: its sizes
// (BatchFromWire, prior_q one a row, demo_count within the batch), then its
// values (BatchValuesValid against num_tasks). False with a drop kind and a
// detail.
bool ReplyToBatch(const wire::SampleReply& r, int num_tasks, Batch* b, std::string* kind,
                  std::string* detail);

class SampleClient : public BatchSource {
 public:
  SampleClient(Participant& p, Identity who, std::string table, uint32_t batch_size, int depth,
               std::chrono::milliseconds resend_after = std::chrono::milliseconds(3000));
  // Replies with a task id outside [0, n) are dropped ("unknown_task"); 0 = unchecked.
  void set_num_tasks(int n) { num_tasks_.store(n); }
  // What requests made from now on ask for (batches already asked for or
  // ready keep theirs): the table, and how many rows of each batch come from
  // the demo table (clamped to the batch size).
  void set_table(const std::string& table) override;
  void set_demo_count(uint32_t n) override;
  bool Next(Batch* out, std::chrono::milliseconds timeout) override;
  uint64_t received() const override;
  uint64_t waits() const override;
  Json DropsJson() const override { return drops_.ToJson(); }
  const DropTally& drops() const { return drops_; }

 private:
  // `info`: who wrote it, checked against its header once it is this client's.
  void OnReply(wire::SampleReply& r, const fdds::SampleInfo& info);
  void TopUpLocked();  // requires mu_

  Identity who_;
  const WriterIdentity& identities_;  // the participant's, which outlives this client
  std::string table_;                 // guarded by mu_
  uint32_t batch_size_;
  uint32_t demo_count_ = 0;  // guarded by mu_
  int depth_;
  uint64_t client_ = 0;  // index in this process: the top byte of our request ids
  std::chrono::milliseconds resend_after_;
  std::atomic<int> num_tasks_{0};
  DropTally drops_{"sample reply"};
  Writer<wire::SampleRequestPubSubType> requests_;

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::map<uint64_t, std::chrono::steady_clock::time_point> outstanding_;  // guarded by mu_
  std::deque<Batch> ready_;                                                // guarded by mu_
  uint64_t next_request_ = 1;                                              // guarded by mu_
  uint64_t seq_ = 0;                                                       // guarded by mu_
  uint64_t received_ = 0;                                                  // guarded by mu_
  uint64_t waits_ = 0;                                                     // guarded by mu_
  std::unique_ptr<Reader<wire::SampleReplyPubSubType>> replies_;
};

}  // namespace mtq::dds

#endif  // MTQ_CORE_SAMPLE_CLIENT_H_
