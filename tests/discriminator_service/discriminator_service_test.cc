// The discriminator service driven in-process on prior and online batches
// from memory (its DDS participant is real: weights go out on a test
// domain): the weights it publishes tell prior states from online ones, and
// their versions rise.
#include "discriminator_service/discriminator_service.h"

#include <chrono>
#include <mutex>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "core/dds.h"
#include "core/nn/random.h"
#include "core/wire_codec.h"
#include "rl/qwale.h"
#include "tests/common/batches.h"
#include "tests/common/in_process.h"

namespace mtq::discriminator {
namespace {

using testing::ContextFromText;
using testing::MemoryBatchSource;

// States around +center in the first four dimensions, noise elsewhere.
Batch States(std::mt19937_64* rng, float center, int n) {
  Batch b;
  b.Resize(n);
  nn::FillNormal(*rng, b.obs.data(), b.obs.size());
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 4; ++k) b.obs[static_cast<size_t>(i) * kObsDim + k] += center;
    b.task[i] = 0;
  }
  b.next_obs = b.obs;
  return b;
}

MemoryBatchSource::Maker Around(float center, uint64_t seed) {
  auto rng = std::make_shared<std::mt19937_64>(seed);
  return [rng, center](const std::string&, uint32_t) { return States(rng.get(), center, 64); };
}

TEST(DiscriminatorServiceTest, PublishesWeightsThatTellPriorFromOnlineStates) {
  testing::TempDir dir;
  const std::string config =
      "run_id: \"disc-in-process\"\nseed: 5\ndds { domain_id: " +
      std::to_string(testing::InProcessDomain(1)) +
      " }\nsac { num_tasks: 2 }\n"
      "discriminator { hidden: 32 batch_size: 64 min_online: 64 publish_every_updates: 20 "
      "mixup: false lr: 1e-3 }\n";
  ProcessContext ctx = ContextFromText("discriminator", config, dir.path());
  dds::Participant p(ctx.config().dds());
  std::mutex mu;
  nn::NetParams newest;
  uint64_t newest_version = 0, received = 0;
  bool rising = true;
  dds::Reader<wire::WeightsPubSubType> reader(p, dds::kDiscriminatorTopic, "discriminator_reader",
                                              [&](wire::Weights& w, const dds::fdds::SampleInfo&) {
                                                nn::NetParams params;
                                                std::string kind;
                                                ASSERT_TRUE(UnpackWeights(w, &params, &kind))
                                                    << kind;
                                                std::lock_guard<std::mutex> lock(mu);
                                                rising = rising && w.version() > newest_version;
                                                newest_version = w.version();
                                                newest = params;
                                                ++received;
                                              });

  auto* prior = new MemoryBatchSource(Around(+1.f, 1));
  auto* online = new MemoryBatchSource(Around(-1.f, 2));
  DiscriminatorService service(ctx, std::unique_ptr<BatchSource>(prior),
                               std::unique_ptr<BatchSource>(online));
  int rc = -1;
  std::thread t([&] { rc = service.Run(); });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (online->received() < 400 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the last weights arrive
  service.Stop();
  t.join();
  EXPECT_EQ(rc, 0);
  ASSERT_GE(online->received(), 400u);
  for (const auto& d : prior->draws()) ASSERT_EQ(d.table, "prior");
  for (const auto& d : online->draws()) ASSERT_EQ(d.table, "online");

  std::lock_guard<std::mutex> lock(mu);
  ASSERT_GT(received, 0u);
  EXPECT_TRUE(rising) << "versions must rise";
  rl::Discriminator d(ctx.config().discriminator(), 0);
  d.Import(newest);
  std::mt19937_64 rng(9);
  std::vector<float> dp, dq;
  d.Predict(States(&rng, +1.f, 256), &dp);
  d.Predict(States(&rng, -1.f, 256), &dq);
  double mp = 0, mq = 0;
  for (float x : dp) mp += x / dp.size();
  for (float x : dq) mq += x / dq.size();
  EXPECT_GT(mp, 0.8) << "D(prior-like states)";
  EXPECT_LT(mq, 0.2) << "D(online-like states)";
}

}  // namespace
}  // namespace mtq::discriminator
