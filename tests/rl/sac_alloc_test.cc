// MtSac::UpdateInPlace allocates nothing after the first call at a batch size.
// malloc is interposed (glibc) and counted while g_counting is set.
#include <atomic>
#include <cstdlib>

#include <gtest/gtest.h>

#include "rl/qwale.h"
#include "rl/sac.h"
#include "tests/rl/sac_test_util.h"

extern "C" void* __libc_malloc(size_t);
extern "C" void* __libc_calloc(size_t, size_t);
extern "C" void* __libc_realloc(void*, size_t);
static std::atomic<bool> g_counting{false};
static std::atomic<long> g_mallocs{0};
extern "C" void* malloc(size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1);
  return __libc_malloc(n);
}
extern "C" void* calloc(size_t a, size_t b) {
  if (g_counting.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1);
  return __libc_calloc(a, b);
}
extern "C" void* realloc(void* p, size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_mallocs.fetch_add(1);
  return __libc_realloc(p, n);
}

namespace mtq::rl {
namespace {

using mtq::config::SacConfig;

TEST(SacAlloc, NoHeapAllocationInSteadyState) {
  for (auto kind : {SacConfig::SINE, SacConfig::LEARNED}) {
    for (auto version : {SacConfig::V2, SacConfig::V1}) {
      SacConfig cfg = test::SmallSacConfig(256, 7);
      cfg.set_embedding(kind);
      cfg.set_version(version);
      for (int threads : {1, 2}) {
        MtSac sac(cfg, 1);
        sac.set_threads(threads);
        Batch b = test::RandomBatch(1, 256, 7);
        sac.UpdateInPlace(b);
        g_mallocs = 0;
        g_counting = true;
        for (int i = 0; i < 3; ++i) sac.UpdateInPlace(b);
        g_counting = false;
        EXPECT_EQ(g_mallocs.load(), 0)
            << SacConfig::Embedding_Name(kind) << " " << SacConfig::Version_Name(version)
            << " threads " << threads;
      }
    }
  }
}

// The strong recipe's options: LayerNorm critics, the BC term with its
// Q-filter on demo rows, and the warm start's objective.
TEST(SacAlloc, NoHeapAllocationWithLayerNormAndBehaviourCloning) {
  for (auto objective : {ActorObjective::kSac, ActorObjective::kBehaviourCloning}) {
    SacConfig cfg = test::SmallSacConfig(256, 7);
    cfg.set_critic_layer_norm(true);
    cfg.set_bc_weight(1.f);
    cfg.set_bc_q_filter(true);
    MtSac sac(cfg, 1);
    sac.set_actor_objective(objective);
    Batch b = test::RandomBatch(1, 256, 7);
    b.demo_count = 128;
    sac.UpdateInPlace(b);
    g_mallocs = 0;
    g_counting = true;
    for (int i = 0; i < 3; ++i) sac.UpdateInPlace(b);
    g_counting = false;
    EXPECT_EQ(g_mallocs.load(), 0) << static_cast<int>(objective);
  }
}

TEST(QwaleAlloc, NoHeapAllocationInSteadyState) {
  mtq::config::DiscriminatorConfig cfg;
  mtq::rl::Discriminator d(cfg, 1);
  Batch p = test::RandomBatch(1, 256, 7), o = test::RandomBatch(2, 256, 7);
  p.prior_q.assign(256, 0.5f);
  d.Update(p, o, 0.2f, 1);
  d.RelabelRewards(&o, 10.f, EnvReward::kNone);
  g_mallocs = 0;
  g_counting = true;
  d.Update(p, o, 0.2f, 1);
  d.RelabelRewards(&o, 10.f, EnvReward::kNone);
  g_counting = false;
  EXPECT_EQ(g_mallocs.load(), 0);
}

}  // namespace
}  // namespace mtq::rl
