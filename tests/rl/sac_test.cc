// learner/sac: embeddings, losses (finite differences), targets, terminal
// masking, policy export and checkpoint round trip.
#include "rl/sac.h"

#include <cmath>
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "core/nn/gemm.h"
#include "core/nn/serialize.h"
#include "tests/rl/grad_check.h"
#include "tests/rl/sac_test_util.h"

namespace mtq::rl {
namespace {

using mtq::config::SacConfig;
using Net = MtSac::Net;

TEST(Embedding, FixedValues) {
  std::vector<float> s = FixedEmbedding(SacConfig::SINE, 2, 7);  // task 3 of 7
  ASSERT_EQ(s.size(), 7u);
  for (int j = 0; j < 7; ++j) EXPECT_FLOAT_EQ(s[j], static_cast<float>(std::sin(3.0 * (j + 1))));
  std::vector<float> o = FixedEmbedding(SacConfig::ONE_HOT, 4, 7);
  for (int j = 0; j < 7; ++j) EXPECT_EQ(o[j], j == 4 ? 1.f : 0.f);
  TaskEmbedding e(SacConfig::SINE, 7);
  nn::Mat x = nn::Mat::Zero(10, 2);
  int32_t t[2] = {2, 0};
  e.Fill(t, 2, &x, 1);
  EXPECT_FLOAT_EQ(x(1, 0), std::sin(3.0f));
  EXPECT_FLOAT_EQ(x(7, 0), static_cast<float>(std::sin(21.0)));
  EXPECT_FLOAT_EQ(x(1, 1), std::sin(1.0f));
  EXPECT_EQ(x(0, 0), 0.f);
  EXPECT_EQ(x(8, 0), 0.f);
  int32_t bad = 7;
  EXPECT_THROW(e.Fill(&bad, 1, &x, 1), std::out_of_range);
}

TEST(Embedding, LearnedIsColumnOfMAndAccumulates) {
  std::mt19937_64 rng(1);
  TaskEmbedding e(SacConfig::LEARNED, 3);
  e.Init(rng);
  nn::Mat x(3, 2);
  int32_t t[2] = {1, 1};
  e.Fill(t, 2, &x, 0);
  for (int j = 0; j < 3; ++j) EXPECT_EQ(x(j, 0), e.params()(3 + j));
  nn::Mat d = nn::Mat::Ones(3, 2);
  e.ZeroGrad();
  e.Accumulate(t, 2, d);
  EXPECT_EQ(e.grads()(3), 2.f);
  EXPECT_EQ(e.grads()(0), 0.f);
}

TEST(SacTargets, HandComputed) {
  const float r[3] = {1.f, -2.f, 0.5f};
  const uint8_t term[3] = {0, 1, 0};
  const float q1[3] = {3.f, 10.f, -1.f}, q2[3] = {4.f, 9.f, -2.f};
  const float logp[3] = {-1.f, 2.f, 0.5f}, alpha[3] = {0.2f, 0.5f, 1.f};
  float y[3];
  SoftTargets(3, r, term, q1, q2, logp, alpha, 0.9f, 2.f, y);
  EXPECT_FLOAT_EQ(y[0], 2.f * 1.f + 0.9f * (3.f + 0.2f));    // min 3, -0.2*-1
  EXPECT_FLOAT_EQ(y[1], 2.f * -2.f);                         // terminal: no bootstrap
  EXPECT_FLOAT_EQ(y[2], 2.f * 0.5f + 0.9f * (-2.f - 0.5f));  // min -2, -1*0.5
  const float vt[3] = {5.f, 6.f, 7.f};
  ValueTargets(3, r, term, vt, 0.5f, 1.f, y);
  EXPECT_FLOAT_EQ(y[0], 1.f + 2.5f);
  EXPECT_FLOAT_EQ(y[1], -2.f);
  EXPECT_FLOAT_EQ(y[2], 0.5f + 3.5f);
}

// The seed zeroed entries 0 and 1 instead of the terminal states: here only
// sample 3 is terminal and only its target drops the bootstrap.
TEST(SacTargets, TerminalMaskingInTheUpdate) {
  for (auto version : {SacConfig::V2, SacConfig::V1}) {
    SacConfig cfg = test::SmallSacConfig();
    cfg.set_version(version);
    cfg.set_reward_scale(3.f);
    MtSac sac(cfg, 1);
    Batch b = test::RandomBatch(2, 6, 3);
    std::fill(b.terminal.begin(), b.terminal.end(), 0);
    b.terminal[3] = 1;
    sac.SampleNoise(b.size);
    sac.CriticLoss(b, false);
    const nn::RowVec& y = sac.last_targets();
    EXPECT_FLOAT_EQ(y(3), 3.f * b.reward[3]);
    for (int i : {0, 1, 2, 4, 5}) EXPECT_GT(std::fabs(y(i) - 3.f * b.reward[i]), 1e-4f) << i;
  }
}

TEST(SacConfigDefaults, V1RewardScaleTwoUnlessSet) {
  SacConfig cfg = test::SmallSacConfig();
  cfg.set_version(SacConfig::V1);
  EXPECT_EQ(MtSac(cfg, 1).reward_scale(), 2.f);
  cfg.set_reward_scale(5.f);
  EXPECT_EQ(MtSac(cfg, 1).reward_scale(), 5.f);
  EXPECT_EQ(MtSac(test::SmallSacConfig(), 1).reward_scale(), 1.f);
}

// Finite differences of loss() against the analytic gradients its last call
// with grads left in t's MLP and, when the embedding is learned, in it too.
void ExpectGradients(const std::string& what, TaskNet& t, bool learned,
                     const std::function<float()>& loss) {
  nn::Vec g = t.mlp.grads();
  EXPECT_EQ(test::CheckGradient(what + " mlp", &t.mlp.params(), g, loss), 0);
  if (learned) {
    nn::Vec ge = t.emb.grads();
    EXPECT_GT(ge.norm(), 0.f) << what;
    EXPECT_EQ(test::CheckGradient(what + " emb", &t.emb.params(), ge, loss), 0);
  }
}

class SacLossGrad : public ::testing::TestWithParam<std::tuple<int, int>> {};

TEST_P(SacLossGrad, AllLosses) {
  SacConfig cfg = test::SmallSacConfig();
  cfg.set_embedding(static_cast<SacConfig::Embedding>(std::get<0>(GetParam())));
  cfg.set_version(static_cast<SacConfig::Version>(std::get<1>(GetParam())));
  const bool v1 = cfg.version() == SacConfig::V1;
  MtSac sac(cfg, 11);
  // a few updates so that targets and online nets differ and alphas vary
  for (int i = 0; i < 3; ++i) sac.Update(test::RandomBatch(100 + i, 8, 3));
  sac.log_alpha()(1) = -0.7f;
  Batch b = test::RandomBatch(5, 8, 3);
  sac.SampleNoise(b.size);
  const bool learned = cfg.embedding() == SacConfig::LEARNED;

  // critic loss w.r.t. q1, q2 and their embeddings
  sac.CriticLoss(b, true);
  for (Net n : {Net::kQ1, Net::kQ2}) {
    ExpectGradients("critic", sac.net(n), learned, [&] { return sac.CriticLoss(b, false); });
  }
  // actor loss w.r.t. the actor and its embedding
  sac.ActorLoss(b, true);
  ExpectGradients("actor", sac.net(Net::kActor), learned, [&] { return sac.ActorLoss(b, false); });
  sac.ActorLoss(b, false);  // restore the cached log-probs / Q's of the unperturbed actor
  if (!v1) {
    sac.AlphaLoss(b, true);
    nn::Vec g = sac.log_alpha_grad();
    EXPECT_EQ(
        test::CheckGradient("alpha", &sac.log_alpha(), g, [&] { return sac.AlphaLoss(b, false); }),
        0);
  } else {
    sac.ValueLoss(b, true);
    ExpectGradients("value", sac.net(Net::kValue), learned,
                    [&] { return sac.ValueLoss(b, false); });
  }
}

INSTANTIATE_TEST_SUITE_P(EmbeddingsAndVersions, SacLossGrad,
                         ::testing::Combine(::testing::Values(SacConfig::SINE, SacConfig::ONE_HOT,
                                                              SacConfig::LEARNED),
                                            ::testing::Values(SacConfig::V2, SacConfig::V1)));

// The strong recipe's options: LayerNorm critics and the BC term on demo rows,
// under both actor objectives.
class SacStrongGrad : public ::testing::TestWithParam<std::tuple<int, int>> {};

TEST_P(SacStrongGrad, CriticAndActorLosses) {
  SacConfig cfg = test::SmallSacConfig();
  cfg.set_embedding(static_cast<SacConfig::Embedding>(std::get<0>(GetParam())));
  cfg.set_critic_layer_norm(true);
  cfg.set_bc_weight(0.7f);
  MtSac sac(cfg, 12);
  for (int i = 0; i < 3; ++i) sac.Update(test::RandomBatch(200 + i, 8, 3));
  sac.set_actor_objective(static_cast<ActorObjective>(std::get<1>(GetParam())));
  Batch b = test::RandomBatch(6, 8, 3);
  b.demo_count = 5;
  sac.SampleNoise(b.size);
  const bool learned = cfg.embedding() == SacConfig::LEARNED;
  sac.CriticLoss(b, true);
  for (Net n : {Net::kQ1, Net::kQ2}) {
    ASSERT_TRUE(sac.net(n).mlp.layer_norm());
    ExpectGradients("critic (LayerNorm)", sac.net(n), learned,
                    [&] { return sac.CriticLoss(b, false); });
  }
  sac.ActorLoss(b, true);
  ExpectGradients("actor (BC term)", sac.net(Net::kActor), learned,
                  [&] { return sac.ActorLoss(b, false); });
}

INSTANTIATE_TEST_SUITE_P(
    EmbeddingsAndObjectives, SacStrongGrad,
    ::testing::Combine(::testing::Values(SacConfig::SINE, SacConfig::LEARNED),
                       ::testing::Values(static_cast<int>(ActorObjective::kSac),
                                         static_cast<int>(ActorObjective::kBehaviourCloning))));

TEST(SacBehaviourCloning, WarmStartClonesTheDemoActions) {
  SacConfig cfg = test::SmallSacConfig(32);
  MtSac sac(cfg, 13);
  sac.set_actor_objective(ActorObjective::kBehaviourCloning);
  Batch b = test::RandomBatch(7, 64, 3);
  // a demonstrator whose action is a fixed function of the observation
  for (int i = 0; i < b.size; ++i) {
    for (int j = 0; j < kActDim; ++j) {
      b.action[static_cast<size_t>(i) * kActDim + j] =
          0.8f * std::tanh(b.obs[static_cast<size_t>(i) * kObsDim + j]);
    }
  }
  b.demo_count = b.size;
  const float first = sac.Update(b).bc_loss;
  float last = first;
  for (int k = 0; k < 1500; ++k) last = sac.Update(b).bc_loss;
  EXPECT_GT(first, 0.1f);
  EXPECT_LT(last, 0.1f * first) << "first " << first << " last " << last;
  Batch none = b;
  none.demo_count = 0;
  EXPECT_EQ(sac.Update(none).bc_loss, 0.f) << "no demo rows, no BC term";
}

TEST(SacBehaviourCloning, QFilterKeepsOnlyDemoActionsTheCriticPrefers) {
  SacConfig cfg = test::SmallSacConfig();
  cfg.set_bc_weight(1.f);
  cfg.set_bc_q_filter(true);
  MtSac sac(cfg, 14);
  Batch b = test::RandomBatch(8, 64, 3);
  b.demo_count = 32;
  const UpdateStats s = sac.Update(b);
  EXPECT_GT(s.bc_filtered, 0.f);
  EXPECT_LT(s.bc_filtered, 1.f) << "a random critic prefers some demo actions, not all";
  cfg.set_bc_q_filter(false);
  MtSac unfiltered(cfg, 14);
  EXPECT_EQ(unfiltered.Update(b).bc_filtered, 1.f);
}

TEST(SacCheckpoint, LayerNormSettingMustMatch) {
  SacConfig cfg = test::SmallSacConfig();
  cfg.set_critic_layer_norm(true);
  MtSac ln(cfg, 1);
  mtq::ckpt::Checkpoint c;
  ln.Save(&c);
  MtSac same(cfg, 2);
  EXPECT_NO_THROW(same.Load(c));
  cfg.set_critic_layer_norm(false);
  MtSac plain(cfg, 3);
  EXPECT_THROW(plain.Load(c), std::runtime_error);
  EXPECT_FALSE(c.meta().at("sac.config").empty()) << "a config-free reader rebuilds from it";
}

TEST(SacPolicy, ExportMatchesActorAndIsDeterministic) {
  SacConfig cfg = test::SmallSacConfig();
  cfg.set_embedding(SacConfig::LEARNED);
  MtSac sac(cfg, 3);
  for (int i = 0; i < 3; ++i) sac.Update(test::RandomBatch(i, 16, 3));
  nn::NetParams p;
  ASSERT_TRUE(p.ParseFromString(sac.ExportPolicy().SerializeAsString()));
  Policy pol = Policy::FromParams(p);
  EXPECT_EQ(pol.num_tasks(), 3);
  Batch b = test::RandomBatch(9, 1, 3);
  std::mt19937_64 r1(1), r2(1);
  auto a1 = pol.Act(b.obs.data(), 2, false, r1);
  auto a2 = pol.Act(b.obs.data(), 2, false, r2);
  EXPECT_EQ(a1, a2);
  auto d = pol.Act(b.obs.data(), 2, true, r1);
  for (float v : d) EXPECT_LE(std::fabs(v), 1.f);
  // deterministic action = tanh(mu) of the learner's actor
  TaskNet& actor = sac.net(Net::kActor);
  int32_t t = 2;
  actor.SetInput(b.obs.data(), &t, nullptr, 1);
  const nn::Mat& out = actor.Forward();
  for (int j = 0; j < 4; ++j) EXPECT_FLOAT_EQ(d[j], std::tanh(out(j, 0)));
}

TEST(SacCriticQ1, MatchesTrainingForward) {
  MtSac sac(test::SmallSacConfig(), 3);
  Batch b = test::RandomBatch(4, 10, 3);
  std::vector<float> q;
  sac.CriticQ1(b, &q);
  TaskNet& q1 = sac.net(Net::kQ1);
  q1.SetInput(b.obs.data(), b.task.data(), b.action.data(), b.size);
  const nn::Mat& out = q1.Forward();
  ASSERT_EQ(q.size(), 10u);
  for (int i = 0; i < 10; ++i) EXPECT_FLOAT_EQ(q[i], out(0, i));
}

void ExpectSameModules(const mtq::ckpt::Checkpoint& a, const mtq::ckpt::Checkpoint& b) {
  ASSERT_EQ(a.module_size(), b.module_size());
  EXPECT_EQ(a.update_step(), b.update_step());
  EXPECT_EQ(a.rng_state(), b.rng_state());
  for (int i = 0; i < a.module_size(); ++i) {
    const auto& ma = a.module(i);
    const auto& mb = b.module(i);
    EXPECT_EQ(ma.name(), mb.name());
    ASSERT_EQ(ma.params().tensor_size(), mb.params().tensor_size());
    for (int j = 0; j < ma.params().tensor_size(); ++j)
      EXPECT_EQ(ma.params().tensor(j).data(), mb.params().tensor(j).data()) << ma.name();
    EXPECT_EQ(ma.adam().step(), mb.adam().step());
    for (int j = 0; j < ma.adam().m_size(); ++j) {
      EXPECT_EQ(ma.adam().m(j).data(), mb.adam().m(j).data());
      EXPECT_EQ(ma.adam().v(j).data(), mb.adam().v(j).data());
    }
  }
}

class SacCheckpoint : public ::testing::TestWithParam<std::tuple<int, int>> {};

TEST_P(SacCheckpoint, RoundTripIsBitwiseContinuation) {
  SacConfig cfg = test::SmallSacConfig(24);
  cfg.set_embedding(static_cast<SacConfig::Embedding>(std::get<0>(GetParam())));
  cfg.set_version(static_cast<SacConfig::Version>(std::get<1>(GetParam())));
  MtSac a(cfg, 7);
  for (int i = 0; i < 4; ++i) a.Update(test::RandomBatch(i, 16, 3));
  mtq::ckpt::Checkpoint c;
  a.Save(&c);
  mtq::ckpt::Checkpoint c2;
  ASSERT_TRUE(c2.ParseFromString(c.SerializeAsString()));
  MtSac b(cfg, 12345);  // other seed: everything must come from the checkpoint
  b.Load(c2);
  for (int i = 4; i < 9; ++i) {
    Batch batch = test::RandomBatch(i, 16, 3);
    UpdateStats sa = a.Update(batch), sb = b.Update(batch);
    EXPECT_EQ(sa.critic_loss, sb.critic_loss);
    EXPECT_EQ(sa.actor_loss, sb.actor_loss);
  }
  mtq::ckpt::Checkpoint ea, eb;
  a.Save(&ea);
  b.Save(&eb);
  ExpectSameModules(ea, eb);
  EXPECT_EQ(b.update_step(), 9u);
  // a config that does not match the checkpoint is refused
  SacConfig other = cfg;
  other.set_hidden(25);
  MtSac wrong(other, 1);
  EXPECT_THROW(wrong.Load(c2), std::runtime_error);
}

INSTANTIATE_TEST_SUITE_P(Kinds, SacCheckpoint,
                         ::testing::Combine(::testing::Values(SacConfig::SINE, SacConfig::LEARNED),
                                            ::testing::Values(SacConfig::V2, SacConfig::V1)));

// Two threads compute what one does, bit for bit (the lockstep single life
// replays on either): every embedding, both versions, the critics' LayerNorm,
// the BC term, every GEMM backend here, a batch size that is not a multiple
// of the vector width; networks large enough that the lanes overlap.
TEST(SacUpdate, TwoThreadsUpdateExactlyAsOne) {
  for (const nn::GemmBackend backend : nn::AvailableGemmBackends()) {
    nn::SetGemmBackend(backend);
    for (auto kind : {SacConfig::SINE, SacConfig::ONE_HOT, SacConfig::LEARNED}) {
      for (auto version : {SacConfig::V2, SacConfig::V1}) {
        for (bool layer_norm : {false, true}) {
          SacConfig cfg = test::SmallSacConfig(192);
          cfg.set_embedding(kind);
          cfg.set_version(version);
          cfg.set_critic_layer_norm(layer_norm);
          cfg.set_bc_weight(0.5f);
          cfg.set_grad_clip_critic(0.5f);  // the joint clip of both critics takes effect
          MtSac one(cfg, 9), two(cfg, 9);
          two.set_threads(2);
          ASSERT_EQ(two.threads(), 2);
          const std::string what =
              std::string(nn::GemmBackendName(backend)) + " " + SacConfig::Embedding_Name(kind) +
              " " + SacConfig::Version_Name(version) + (layer_norm ? " layer norm" : "");
          for (int i = 0; i < 4; ++i) {
            Batch batch = test::RandomBatch(100 + i, 197, 3);
            batch.demo_count = 9;
            const UpdateStats a = one.Update(batch), b = two.Update(batch);
            ASSERT_EQ(a.critic_loss, b.critic_loss) << what << " update " << i;
            ASSERT_EQ(a.actor_loss, b.actor_loss) << what << " update " << i;
            ASSERT_EQ(a.bc_loss, b.bc_loss) << what << " update " << i;
          }
          mtq::ckpt::Checkpoint ca, cb;
          one.Save(&ca);
          two.Save(&cb);
          SCOPED_TRACE(what);
          ExpectSameModules(ca, cb);
        }
      }
    }
  }
  nn::SetGemmBackend(nn::GemmBackend::kEigen);
  MtSac sac(test::SmallSacConfig(), 1);
  EXPECT_THROW(sac.set_threads(3), std::invalid_argument);
  EXPECT_EQ(sac.threads(), 1);
}

TEST(SacUpdate, StatsAreFiniteAndAlphaMoves) {
  MtSac sac(test::SmallSacConfig(), 2);
  UpdateStats s;
  for (int i = 0; i < 20; ++i) s = sac.Update(test::RandomBatch(i, 32, 3));
  EXPECT_TRUE(std::isfinite(s.critic_loss));
  EXPECT_TRUE(std::isfinite(s.actor_loss));
  EXPECT_TRUE(std::isfinite(s.mean_entropy));
  ASSERT_EQ(s.alpha.size(), 3u);
  EXPECT_NE(s.alpha[0], 1.f);
  EXPECT_EQ(sac.update_step(), 20u);
}

}  // namespace
}  // namespace mtq::rl
