// The discriminator process: samples prior and online batches from the
// replay server, trains the QWALE discriminator D(s) (prior = 1 with weight
// task_weight * exp(q - b), online = 0) and publishes its weights on
// mtq/discriminator.
#ifndef MTQ_DISCRIMINATOR_SERVICE_DISCRIMINATOR_SERVICE_H_
#define MTQ_DISCRIMINATOR_SERVICE_DISCRIMINATOR_SERVICE_H_

#include <atomic>
#include <memory>

#include "core/dds.h"
#include "core/metrics.h"
#include "core/process.h"
#include "core/sample_client.h"
#include "discriminator_service/qwale.h"

namespace mtq::qwale {

class DiscriminatorService {
 public:
  explicit DiscriminatorService(ProcessContext& ctx);
  ~DiscriminatorService();
  int Run();

 private:
  void Publish();
  std::string Counters() const;

  ProcessContext& ctx_;
  dds::Identity who_;
  std::unique_ptr<Discriminator> disc_;
  std::atomic<uint64_t> updates_{0};
  std::atomic<uint64_t> version_{0};
  std::atomic<double> last_loss_{0};
  uint64_t seq_ = 0;
  MetricsFile metrics_;

  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Writer<wire::WeightsPubSubType>> writer_;
  std::unique_ptr<dds::SampleClient> prior_;
  std::unique_ptr<dds::SampleClient> online_;
  std::unique_ptr<dds::StatusReporter> status_;
};

}  // namespace mtq::qwale

#endif  // MTQ_DISCRIMINATOR_SERVICE_DISCRIMINATOR_SERVICE_H_
