// acting::PolicySlot and rl::Policy::FromParams against hostile policy
// samples: metadata that would size gigabytes, NaN weights, a version near
// 2^64. Each is refused and counted, and a real policy after it still lands.
#include "acting/policy_slot.h"

#include <chrono>
#include <cstring>
#include <limits>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "core/wire_codec.h"
#include "rl/sac.h"

namespace mtq::acting {
namespace {

nn::NetParams RealPolicy() {
  config::SacConfig cfg;
  cfg.set_num_tasks(7);
  cfg.set_hidden(32);
  return rl::MtSac(cfg, 1).ExportPolicy();
}

wire::Weights Pack(const nn::NetParams& p, uint64_t version) {
  wire::Weights w;
  PackWeights(p, "actor", version, &w);
  return w;
}

TEST(PolicySlot, MetadataThatWouldSizeGigabytesIsRefusedBeforeAllocating) {
  const nn::NetParams real = RealPolicy();
  EXPECT_NO_THROW(rl::Policy::FromParams(real));  // the control
  for (const auto& [key, value, message] :
       std::vector<std::tuple<std::string, std::string, std::string>>{
           {"emb.num_tasks", "1000000000", "emb.num_tasks 1000000000 outside [1, 64]"},
           {"emb.num_tasks", "0", "emb.num_tasks 0 outside"},
           {"sizes", "46,100000,100000,8", "outside the bounds"},
           {"sizes", "46,-5,8", "outside the bounds"}}) {
    nn::NetParams p = real;
    (*p.mutable_meta())[key] = value;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      rl::Policy::FromParams(p);
      ADD_FAILURE() << key << " " << value << " accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(100)) << value;
  }
  PolicySlot slot;
  DropTally drops("test");
  nn::NetParams huge = real;
  (*huge.mutable_meta())["emb.num_tasks"] = "1000000000";
  EXPECT_FALSE(slot.Offer(Pack(huge, 5), &drops));
  EXPECT_EQ(drops.Count("bad_params"), 1u);
  EXPECT_TRUE(slot.Offer(Pack(real, 5), &drops));
}

TEST(PolicySlot, NonFiniteWeightsAndImplausibleVersionsAreRefusedAndCounted) {
  const nn::NetParams real = RealPolicy();
  PolicySlot slot;
  DropTally drops("test");
  for (const float bad :
       {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    nn::NetParams p = real;
    std::string* data = p.mutable_tensor(p.tensor_size() - 1)->mutable_data();
    std::memcpy(data->data(), &bad, sizeof bad);
    EXPECT_FALSE(slot.Offer(Pack(p, 3), &drops));
  }
  EXPECT_EQ(drops.Count("non_finite"), 2u);
  EXPECT_EQ(slot.version(), 0u);
  // UINT64_MAX (or anything above 2^40) would make every real version stale.
  EXPECT_FALSE(slot.Offer(Pack(real, std::numeric_limits<uint64_t>::max()), &drops));
  EXPECT_FALSE(slot.Offer(Pack(real, PolicySlot::kMaxPlausibleVersion + 1), &drops));
  EXPECT_EQ(drops.Count("implausible_version"), 2u);
  // The controls: real versions land, in order; an older one is stale.
  EXPECT_TRUE(slot.Offer(Pack(real, 3), &drops));
  EXPECT_TRUE(slot.Offer(Pack(real, PolicySlot::kMaxPlausibleVersion), &drops));
  EXPECT_FALSE(slot.Offer(Pack(real, 4), &drops));
  EXPECT_EQ(drops.Count("stale_version"), 1u);
  uint64_t v = 0;
  ASSERT_NE(slot.Get(&v), nullptr);
  EXPECT_EQ(v, PolicySlot::kMaxPlausibleVersion);
}

}  // namespace
}  // namespace mtq::acting
