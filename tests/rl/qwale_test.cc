// discriminator_service/qwale: reward, weights, BCE, gradients, learning.
#include "rl/qwale.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/nn/random.h"
#include "tests/rl/grad_check.h"
#include "tests/rl/sac_test_util.h"

namespace mtq::rl {
namespace {

TEST(QwaleReward, Formula) {
  EXPECT_FLOAT_EQ(DiscriminatorReward(0.f), -std::log(1.f + 1e-10f));
  EXPECT_NEAR(DiscriminatorReward(0.5f), std::log(2.f), 1e-6);
  EXPECT_NEAR(DiscriminatorReward(1.f), -std::log(1e-10f), 1e-3);  // finite at D = 1
  EXPECT_NEAR(DiscriminatorRewardFromLogit(0.f), std::log(2.f), 1e-6);
  EXPECT_NEAR(DiscriminatorRewardFromLogit(2.f), DiscriminatorReward(1.f / (1.f + std::exp(-2.f))),
              1e-5);
  EXPECT_TRUE(std::isfinite(DiscriminatorRewardFromLogit(100.f)));
}

TEST(QwaleWeights, HandComputed) {
  const float q[4] = {0.f, 1.f, 0.5f, 0.25f};
  const int32_t task[4] = {2, 2, 0, 1};
  std::vector<float> w = PriorWeights(q, task, 4, /*baseline=*/0.5f, /*life_task=*/2, 0.5f);
  EXPECT_FLOAT_EQ(w[0], std::exp(-0.5f));
  EXPECT_FLOAT_EQ(w[1], std::exp(0.5f));
  EXPECT_FLOAT_EQ(w[2], 0.5f * 1.f);  // other task, q == baseline
  EXPECT_FLOAT_EQ(w[3], 0.5f * std::exp(-0.25f));
  // No life (life_task -1, a cluster outside a single life): no task is
  // another's, every weight is exp(q - b) alone.
  w = PriorWeights(q, task, 4, 0.5f, /*life_task=*/-1, 0.5f);
  EXPECT_FLOAT_EQ(w[2], 1.f);
  EXPECT_FLOAT_EQ(w[3], std::exp(-0.25f));
  const float raw[3] = {-2.f, 2.f, 0.f};
  QNormaliser n = QNormaliser::Fit(raw, 3);
  EXPECT_FLOAT_EQ(n(-2.f), 0.f);
  EXPECT_FLOAT_EQ(n(2.f), 1.f);
  EXPECT_FLOAT_EQ(n(0.f), 0.5f);
  EXPECT_FLOAT_EQ(n(4.f), 1.5f);  // the baseline is not clipped
}

TEST(QwaleBce, StableAndHandComputed) {
  const float z[3] = {0.f, 50.f, -50.f}, y[3] = {1.f, 0.f, 0.f}, w[3] = {2.f, 1.f, 1.f};
  float dz[3];
  const float l = WeightedBceWithLogits(3, z, y, w, dz);
  EXPECT_NEAR(l, (2.f * std::log(2.f) + 50.f + 0.f) / 3.f, 1e-4);
  EXPECT_NEAR(dz[0], 2.f * (0.5f - 1.f) / 3.f, 1e-6);
  EXPECT_NEAR(dz[1], 1.f / 3.f, 1e-6);
  EXPECT_NEAR(dz[2], 0.f, 1e-6);
}

mtq::Batch Cloud(std::mt19937_64& rng, int n, float cx, float cy, float sd, int task) {
  mtq::Batch b;
  b.Resize(n);
  nn::FillNormal(rng, b.obs.data(), b.obs.size());
  for (int i = 0; i < n; ++i) {
    float* o = &b.obs[static_cast<size_t>(i) * kObsDim];
    o[0] = cx + sd * o[0];
    o[1] = cy + sd * o[1];
    for (int j = 2; j < kObsDim; ++j) o[j] *= 0.1f;
    b.task[i] = task;
  }
  for (float& a : b.action) a = 0.3f;
  return b;
}

TEST(QwaleDiscriminator, LossGradient) {
  for (bool sa : {false, true}) {
    mtq::config::DiscriminatorConfig cfg;
    cfg.set_hidden(12);
    cfg.set_state_action(sa);
    Discriminator d(cfg, 1);
    std::mt19937_64 rng(2);
    nn::Mat x(d.in_dim(), 10);
    nn::FillNormal(rng, x.data(), x.size());
    std::vector<float> y(10), w(10);
    for (int i = 0; i < 10; ++i) {
      y[i] = nn::Uniform01(rng);  // mixup labels are fractional
      w[i] = 0.2f + nn::Uniform01(rng);
    }
    d.LossAndGrad(x, y.data(), w.data(), true);
    nn::Vec g = d.mlp().grads();
    EXPECT_EQ(test::CheckGradient(
                  "discriminator", &d.mlp().params(), g,
                  [&] { return d.LossAndGrad(x, y.data(), w.data(), false); }, 60),
              0);
  }
}

float MeanD(const Discriminator& d, const mtq::Batch& b) {
  std::vector<float> p;
  d.Predict(b, &p);
  double s = 0;
  for (float v : p) s += v;
  return static_cast<float>(s / p.size());
}

TEST(QwaleDiscriminator, SeparatesTwoClouds) {
  mtq::config::DiscriminatorConfig cfg;
  cfg.set_lr(1e-3f);
  Discriminator d(cfg, 3);  // mixup on (default)
  std::mt19937_64 rng(4);
  for (int it = 0; it < 300; ++it) {
    mtq::Batch prior = Cloud(rng, 64, 1.f, 1.f, 0.3f, 0);
    mtq::Batch online = Cloud(rng, 64, -1.f, -1.f, 0.3f, 0);
    d.Update(prior, online, 0.f, 0);
  }
  mtq::Batch prior = Cloud(rng, 200, 1.f, 1.f, 0.3f, 0);
  mtq::Batch online = Cloud(rng, 200, -1.f, -1.f, 0.3f, 0);
  EXPECT_GT(MeanD(d, prior), 0.8f);
  EXPECT_LT(MeanD(d, online), 0.2f);
  // rewards: higher on prior-like states, scale and env reward applied
  mtq::Batch r = prior;
  std::fill(r.reward.begin(), r.reward.end(), 1.f);
  d.RelabelRewards(&r, 10.f, EnvReward::kOutsideScale);
  std::vector<float> dp;
  d.Predict(prior, &dp);
  EXPECT_NEAR(r.reward[0], 10.f * DiscriminatorReward(dp[0]) + 1.f, 1e-3f * r.reward[0]);
}

// Prior = clusters A (far) and B (on top of the online data). The optimum of the
// weighted BCE at B is w p_B / (w p_B + p_online): raising B's weights (via a
// larger prior Q, or keeping them on-task) raises D at B.
float DAtB(float q_b, int task_b, uint64_t seed) {
  mtq::config::DiscriminatorConfig cfg;
  cfg.set_lr(1e-3f);
  cfg.set_mixup(false);
  Discriminator d(cfg, seed);
  std::mt19937_64 rng(seed + 1);
  for (int it = 0; it < 300; ++it) {
    mtq::Batch a = Cloud(rng, 32, 1.f, 1.f, 0.3f, 0);
    mtq::Batch b = Cloud(rng, 32, -1.f, -1.f, 0.3f, task_b);
    mtq::Batch prior = a;
    prior.Resize(64);
    std::copy(b.obs.begin(), b.obs.end(), prior.obs.begin() + 32 * kObsDim);
    std::copy(b.task.begin(), b.task.end(), prior.task.begin() + 32);
    prior.prior_q.assign(64, 0.f);
    std::fill(prior.prior_q.begin() + 32, prior.prior_q.end(), q_b);
    mtq::Batch online = Cloud(rng, 64, -1.f, -1.f, 0.3f, 0);
    d.Update(prior, online, /*baseline=*/0.f, /*life_task=*/0);
  }
  mtq::Batch probe = Cloud(rng, 200, -1.f, -1.f, 0.3f, 0);
  return MeanD(d, probe);
}

TEST(QwaleDiscriminator, RaisingPriorWeightsRaisesD) {
  const float base = DAtB(0.f, 0, 10);
  const float raised = DAtB(1.f, 0, 10);
  const float off_task = DAtB(0.f, 3, 10);
  std::printf("D at B: base %.3f raised %.3f off-task %.3f\n", base, raised, off_task);
  EXPECT_GT(raised, base + 0.1f);
  EXPECT_LT(off_task, base - 0.05f);
}

TEST(QwaleDiscriminator, ExportImport) {
  mtq::config::DiscriminatorConfig cfg;
  Discriminator a(cfg, 1), b(cfg, 2);
  b.Import(a.Export());
  std::mt19937_64 rng(1);
  mtq::Batch x = Cloud(rng, 5, 0.f, 0.f, 1.f, 0);
  std::vector<float> pa, pb;
  a.Predict(x, &pa);
  b.Predict(x, &pb);
  EXPECT_EQ(pa, pb);
}

TEST(QwaleTaskQ, EachTaskItsOwnRangeAndTheGlobalOneForAnUnseenTask) {
  // Task 0's Q spans [-800, -600], task 1's [1000, 1800]: one range over
  // both would put all of task 0 within 0-0.08 (nearly flat weights).
  const float raw[5] = {-800.f, -700.f, -600.f, 1000.f, 1800.f};
  const int32_t task[5] = {0, 0, 0, 1, 1};
  const TaskQNormaliser n = TaskQNormaliser::Fit(raw, task, 5);
  EXPECT_FLOAT_EQ(n(0, -800.f), 0.f);
  EXPECT_FLOAT_EQ(n(0, -700.f), 0.5f);
  EXPECT_FLOAT_EQ(n(0, -600.f), 1.f);
  EXPECT_FLOAT_EQ(n(1, 1400.f), 0.5f);
  EXPECT_FLOAT_EQ(n(1, 2200.f), 1.5f);  // a baseline outside the range is not clipped
  EXPECT_FLOAT_EQ(n(5, -800.f), 0.f);   // no samples of task 5: the range over all
  EXPECT_FLOAT_EQ(n(5, 1800.f), 1.f);
  mtq::Batch b;
  b.Resize(5);
  b.prior_q.assign(raw, raw + 5);
  std::copy(task, task + 5, b.task.begin());
  n.Apply(&b);
  EXPECT_EQ(b.prior_q, (std::vector<float>{0.f, 0.5f, 1.f, 0.f, 1.f}));
  std::vector<float> q{0.f, 0.25f, 1.f};
  DenormaliseQ(-866.f, 1768.f, &q);
  EXPECT_FLOAT_EQ(q[0], -866.f);
  EXPECT_FLOAT_EQ(q[1], -866.f + 0.25f * 2634.f);
  EXPECT_FLOAT_EQ(q[2], 1768.f);
}

TEST(QwaleTaskQ, PriorRawQReadsTheColumnBackOrAsksTheCriticOnMaskedStates) {
  const auto cfg = mtq::test::SmallSacConfig(16, 3);
  MtSac frozen(cfg, 3);
  mtq::Batch prior = mtq::test::RandomBatch(5, 8, 3);
  prior.prior_q = {0.f, 0.5f, 1.f, 0.25f, 0.f, 1.f, 0.5f, 0.75f};
  const std::vector<float> unmasked = PriorRawQ(prior, frozen, false, -10.f, 10.f);
  EXPECT_FLOAT_EQ(unmasked[1], 0.f);
  EXPECT_FLOAT_EQ(unmasked[2], 10.f);
  mtq::MaskGoals(&prior);
  std::vector<float> critic;
  frozen.CriticQ1(prior, &critic);
  EXPECT_EQ(PriorRawQ(prior, frozen, true, -10.f, 10.f), critic);
  prior.prior_q.clear();
  EXPECT_THROW(PriorRawQ(prior, frozen, false, -10.f, 10.f), std::invalid_argument);
}

TEST(QwaleRelabel, EnvRewardInsideOrOutsideTheScale) {
  mtq::config::DiscriminatorConfig cfg;
  Discriminator d(cfg, 1);
  std::mt19937_64 rng(1);
  const mtq::Batch x = Cloud(rng, 6, 0.f, 0.f, 1.f, 0);
  mtq::Batch none = x, inside = x, outside = x;
  for (mtq::Batch* b : {&none, &inside, &outside}) b->reward.assign(6, 3.f);
  d.RelabelRewards(&none, 10.f, EnvReward::kNone);
  d.RelabelRewards(&inside, 10.f, EnvReward::kInsideScale);
  d.RelabelRewards(&outside, 10.f, EnvReward::kOutsideScale);
  for (int i = 0; i < 6; ++i) {
    const float rd = none.reward[i] / 10.f;  // -log(1 - D(s))
    EXPECT_GT(rd, 0.f);
    EXPECT_NEAR(inside.reward[i], 10.f * (rd + 3.f), 1e-4);   // the official QWALE code
    EXPECT_NEAR(outside.reward[i], 10.f * rd + 3.f, 1e-4);    // the seed's variant
  }
  using SL = mtq::config::SingleLifeConfig;
  SL sl;
  EXPECT_TRUE(sl.add_env_reward());  // on by default: every task here is dense
  EXPECT_EQ(EnvRewardOf(SL::MT_QWALE, sl), EnvReward::kInsideScale);
  EXPECT_EQ(EnvRewardOf(SL::QWALE_SINGLE_TASK, sl), EnvReward::kInsideScale);
  EXPECT_EQ(EnvRewardOf(SL::MT_QWALE_ENV_REWARD, sl), EnvReward::kOutsideScale);
  sl.set_add_env_reward(false);
  EXPECT_EQ(EnvRewardOf(SL::MT_QWALE, sl), EnvReward::kNone);
  EXPECT_EQ(EnvRewardOf(SL::MT_QWALE_ENV_REWARD, sl), EnvReward::kOutsideScale);
}

TEST(QwaleRelabel, SacAddsNoScaleOfItsOwnToRelabelledRewards) {
  // SAC v1 with reward_scale unset scales by 2: on the discriminator's reward
  // (already x single_life.reward_scale) that made it x20.
  auto cfg = mtq::test::SmallSacConfig(16, 3);
  cfg.set_version(mtq::config::SacConfig::V1);
  cfg.clear_reward_scale();
  EXPECT_FLOAT_EQ(MtSac(cfg, 1).reward_scale(), 2.f);
  EXPECT_FLOAT_EQ(MtSac(SacConfigForRelabelledRewards(cfg), 1).reward_scale(), 1.f);
  cfg.set_version(mtq::config::SacConfig::V2);
  cfg.set_reward_scale(5.f);
  EXPECT_FLOAT_EQ(MtSac(SacConfigForRelabelledRewards(cfg), 1).reward_scale(), 1.f);
}

}  // namespace
}  // namespace mtq::rl
