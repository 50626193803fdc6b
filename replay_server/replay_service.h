// The replay process: mtq/transitions -> ReplayStore (with WAL); answers
// mtq/sample_request on mtq/sample_reply; exports the online tables as a prior
// dataset on the control command "export_prior".
#ifndef MTQ_REPLAY_SERVER_REPLAY_SERVICE_H_
#define MTQ_REPLAY_SERVER_REPLAY_SERVICE_H_

#include <atomic>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <thread>

#include "core/dds.h"
#include "core/metrics.h"
#include "core/process.h"
#include "core/wire_codec.h"
#include "replay_server/replay_store.h"

namespace mtq::replay {

class ReplayService {
 public:
  explicit ReplayService(ProcessContext& ctx);
  ~ReplayService();
  int Run();

  ReplayStore& store() { return *store_; }

 private:
  void InsertLoop();  // takes transitions as the rate limiter allows
  // Of this run and named after its writer; else counted, and false.
  bool FromThisRun(const wire::MsgHeader& header, const dds::fdds::SampleInfo& info);
  // Header and size checks; counts and returns false for a malformed batch.
  bool ValidateTransitions(const wire::TransitionBatch& w, const dds::fdds::SampleInfo& info,
                           Batch* b);
  void OnRequest(wire::SampleRequest& r);
  void OnControl(wire::Control& c);
  // Serves requests in order; `limited` = the learner's rate-limited queue.
  void ServeLoop(bool limited);
  void Reply(const wire::SampleRequest& r, const Batch& b);
  void WriteMetrics();
  Json CounterValues() const;
  std::string Counters() const { return JsonText(CounterValues()); }

  ProcessContext& ctx_;
  dds::Identity who_;
  std::unique_ptr<ReplayStore> store_;
  mtq::DropTally drops_{"replay input"};

  std::mutex mu_;
  std::condition_variable cv_;
  static constexpr size_t kMaxQueuedRequests = 256;  // a queue's bound (queue_full drops)
  std::deque<wire::SampleRequest> limited_queue_;    // guarded by mu_
  std::deque<wire::SampleRequest> unlimited_queue_;  // guarded by mu_
  std::deque<std::string> exports_;                  // guarded by mu_
  bool stopping_ = false;                            // guarded by mu_
  std::mutex reply_mu_;                              // serialises the reply writer
  uint64_t reply_seq_ = 0;                           // guarded by reply_mu_
  std::atomic<uint64_t> replies_{0};
  std::atomic<uint64_t> batches_in_{0};
  std::atomic<uint64_t> insert_waits_{0};
  std::atomic<uint64_t> wal_retries_{0};  // a batch tried again after a WAL error

  MetricsFile metrics_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<wire::SampleReplyPubSubType>> reply_writer_;
  std::unique_ptr<dds::Reader<wire::TransitionBatchPubSubType>> transitions_reader_;
  std::unique_ptr<dds::Reader<wire::SampleRequestPubSubType>> request_reader_;
  std::unique_ptr<dds::Reader<wire::ControlPubSubType>> control_reader_;
  std::unique_ptr<dds::StatusReporter> status_;
  std::vector<std::thread> workers_;
};

}  // namespace mtq::replay

#endif  // MTQ_REPLAY_SERVER_REPLAY_SERVICE_H_
