// core/nn: layers, head, optimizers, serialisation.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/nn/mlp.h"
#include "core/nn/optim.h"
#include "core/nn/random.h"
#include "core/nn/serialize.h"
#include "core/nn/tanh_gaussian.h"
#include "tests/rl/grad_check.h"

namespace mtq::nn {
namespace {

Mat RandomMat(std::mt19937_64& rng, int r, int c, float scale = 1.f) {
  Mat m(r, c);
  FillNormal(rng, m.data(), m.size());
  return m * scale;
}

// loss = sum(out .* R) for a fixed random R: checks Dense (1 layer) and
// Dense+ReLU stacks, weight and input gradients.
void CheckMlp(std::vector<int> sizes, bool layer_norm = false) {
  std::mt19937_64 rng(3);
  MLP mlp(sizes, layer_norm);
  mlp.XavierInit(rng);
  mlp.b(0).setRandom();
  if (layer_norm) {  // gains and biases away from 1 and 0, so that their gradients are tested
    for (int l = 0; l + 1 < mlp.num_layers(); ++l) {
      mlp.ln_gain(l) = Vec::Ones(sizes[l + 1]) + 0.3f * Vec::Random(sizes[l + 1]);
      mlp.ln_bias(l) = 0.2f * Vec::Random(sizes[l + 1]);
    }
  }
  const int B = 5;
  Mat x = RandomMat(rng, sizes.front(), B);
  Mat R = RandomMat(rng, sizes.back(), B);
  auto loss = [&] { return (mlp.Forward(x).array() * R.array()).sum(); };
  loss();
  mlp.ZeroGrad();
  Mat dx;
  mlp.Backward(R, true, &dx);
  Vec g = mlp.grads();
  EXPECT_EQ(test::CheckGradient("mlp params", &mlp.params(), g, loss, 60), 0);
  // input gradient
  Vec xv = Eigen::Map<Vec>(x.data(), x.size());
  Vec gx = Eigen::Map<Vec>(dx.data(), dx.size());
  auto loss_x = [&] {
    Mat xx = Eigen::Map<Mat>(xv.data(), x.rows(), x.cols());
    return (mlp.Forward(xx).array() * R.array()).sum();
  };
  EXPECT_EQ(test::CheckGradient("mlp input", &xv, gx, loss_x, 60), 0);
  // partial input gradient = the matching rows of the full one
  loss();
  Mat dpart;
  mlp.Backward(R, false, &dpart, 1, 2);
  EXPECT_TRUE(dpart.isApprox(dx.middleRows(1, 2)));
  // Predict equals Forward
  Mat out, sa, sb;
  mlp.Predict(x, &out, &sa, &sb);
  EXPECT_TRUE(out.isApprox(mlp.Forward(x)));
}

TEST(NnGrad, DenseLayer) { CheckMlp({6, 3}); }
TEST(NnGrad, DenseReluStack) { CheckMlp({6, 9, 7, 3}); }
TEST(NnGrad, LayerNormReluStack) { CheckMlp({6, 9, 7, 3}, /*layer_norm=*/true); }

TEST(LayerNorm, HiddenLayersAreScaleInvariantAndPredictMatchesForward) {
  std::mt19937_64 rng(5);
  MLP mlp({4, 32, 1}, true);
  mlp.XavierInit(rng);  // biases 0: LayerNorm(W (c x)) = LayerNorm(W x) for any c > 0
  const Mat x = RandomMat(rng, 4, 6);
  Mat out, sa, sb;
  mlp.Predict(x, &out, &sa, &sb);
  EXPECT_TRUE(out.isApprox(mlp.Forward(x)));
  const Mat big = mlp.Forward(x * 100.f);
  EXPECT_LT((big - out).cwiseAbs().maxCoeff(), 1e-3f);
}

TEST(NnGrad, ReluBackwardMasks) {
  Mat y(1, 4);
  y << 0.f, 2.f, 0.f, 1.f;
  Mat dy = Mat::Ones(1, 4);
  ReluBackward(y, &dy);
  EXPECT_EQ(dy(0, 0), 0.f);
  EXPECT_EQ(dy(0, 1), 1.f);
  EXPECT_EQ(dy(0, 2), 0.f);
}

TEST(NnInit, XavierBounds) {
  std::mt19937_64 rng(1);
  MLP mlp({100, 50});
  mlp.XavierInit(rng);
  const float a = std::sqrt(6.f / 150.f);
  EXPECT_LE(mlp.W(0).cwiseAbs().maxCoeff(), a);
  EXPECT_GT(mlp.W(0).cwiseAbs().maxCoeff(), 0.9f * a);
  EXPECT_NEAR(mlp.W(0).mean(), 0.f, 0.01f);
  EXPECT_EQ(mlp.b(0).squaredNorm(), 0.f);
}

TEST(TanhGaussian, LogProbMatchesDoubleFormula) {
  std::mt19937_64 rng(5);
  const int A = 4, B = 6;
  Mat out = RandomMat(rng, 2 * A, B);
  out(A, 0) = 5.f;        // clamped to 2
  out(A + 1, 1) = -30.f;  // clamped to -20
  Mat eps = RandomMat(rng, A, B);
  TanhGaussianHead head(A);
  head.Forward(out, eps);
  for (int i = 0; i < B; ++i) {
    double lp = 0;
    for (int j = 0; j < A; ++j) {
      const double ls = std::min(std::max<double>(out(A + j, i), -20.0), 2.0);
      const double u = out(j, i) + std::exp(ls) * eps(j, i);
      EXPECT_NEAR(head.action()(j, i), std::tanh(u), 1e-6);
      const double gauss = -0.5 * eps(j, i) * eps(j, i) - ls - 0.5 * std::log(2 * M_PI);
      lp += gauss - std::log(1.0 - std::tanh(u) * std::tanh(u));
    }
    EXPECT_NEAR(head.log_prob()(i), lp, 1e-3 * std::max(1.0, std::fabs(lp))) << i;
  }
}

TEST(TanhGaussian, Gradient) {
  std::mt19937_64 rng(6);
  const int A = 4, B = 5;
  Mat out = RandomMat(rng, 2 * A, B, 0.5f);
  out(A, 2) = 3.f;  // outside the clamp: zero gradient
  Mat eps = RandomMat(rng, A, B);
  Mat Ra = RandomMat(rng, A, B);
  RowVec Rl = RandomMat(rng, 1, B).row(0);
  TanhGaussianHead head(A);
  auto loss = [&] {
    head.Forward(out, eps);
    return (head.action().array() * Ra.array()).sum() + head.log_prob().dot(Rl);
  };
  loss();
  Mat d;
  head.Backward(Ra, Rl, &d);
  EXPECT_EQ(d(A, 2), 0.f);
  Vec ov = Eigen::Map<Vec>(out.data(), out.size());
  Vec g = Eigen::Map<Vec>(d.data(), d.size());
  auto loss_v = [&] {
    out = Eigen::Map<Mat>(ov.data(), 2 * A, B);
    return loss();
  };
  EXPECT_EQ(test::CheckGradient("head", &ov, g, loss_v, 100), 0);
}

TEST(Optim, AdamMatchesHandComputedSteps) {
  Vec p(2), g(2);
  p << 1.f, -2.f;
  Adam adam({2}, 0.1f);
  g << 0.5f, -1.f;
  adam.Step(&p, g);
  // step 1: mhat = g, vhat = g^2 -> p -= lr * g / (|g| + eps)
  EXPECT_NEAR(p(0), 1.f - 0.1f, 1e-6);
  EXPECT_NEAR(p(1), -2.f + 0.1f, 1e-6);
  g << 1.f, 0.f;
  adam.Step(&p, g);
  const double m = (0.9 * 0.1 * 0.5 + 0.1 * 1.0) / (1 - 0.81);
  const double v = (0.999 * 0.001 * 0.25 + 0.001 * 1.0) / (1 - 0.999 * 0.999);
  EXPECT_NEAR(p(0), 0.9 - 0.1 * m / (std::sqrt(v) + 1e-8), 1e-6);
  EXPECT_EQ(adam.step(), 2);
}

TEST(Optim, ClipAndPolyak) {
  Vec a(2), b(1);
  a << 3.f, 0.f;
  b << 4.f;
  EXPECT_FLOAT_EQ(ClipGradNorm({&a, &b}, 1.f), 5.f);
  EXPECT_NEAR(std::sqrt(a.squaredNorm() + b.squaredNorm()), 1.f, 1e-5);
  Vec c(1);
  c << 0.5f;
  EXPECT_FLOAT_EQ(ClipGradNorm({&c}, 1.f), 0.5f);
  EXPECT_FLOAT_EQ(c(0), 0.5f);  // below the bound: untouched
  EXPECT_FLOAT_EQ(ClipGradNorm({&c}, 0.f), 0.5f);
  Vec s(1), t(1);
  s << 1.f;
  t << 0.f;
  Polyak(s, &t, 0.25f);
  EXPECT_FLOAT_EQ(t(0), 0.25f);
}

TEST(Serialize, MlpAndAdamRoundTrip) {
  std::mt19937_64 rng(8);
  MLP a({5, 7, 2}), b({5, 7, 2});
  a.XavierInit(rng);
  NetParams p;
  a.Save(&p, "x.");
  NetParams q;
  ASSERT_TRUE(q.ParseFromString(p.SerializeAsString()));
  b.Load(q, "x.");
  EXPECT_EQ(a.params(), b.params());
  MLP wrong({5, 8, 2});
  EXPECT_THROW(wrong.Load(q, "x."), std::runtime_error);
  MLP ln_a({5, 7, 2}, true), ln_b({5, 7, 2}, true);
  ln_a.XavierInit(rng);
  ln_a.ln_gain(0).setConstant(1.5f);
  NetParams pl;
  ln_a.Save(&pl, "x.");
  ln_b.Load(pl, "x.");
  EXPECT_EQ(ln_a.params(), ln_b.params());
  EXPECT_THROW(b.Load(pl, "x."), std::runtime_error) << "LayerNorm parameters into a plain MLP";
  EXPECT_THROW(ln_b.Load(q, "x."), std::runtime_error) << "plain parameters into a LayerNorm MLP";
  Adam adam({3, 2}, 0.01f), adam2({3, 2}, 0.01f);
  Vec p1 = Vec::Ones(3), g1 = Vec::Constant(3, 0.3f), p2 = Vec::Ones(2), g2 = Vec::Ones(2);
  adam.Step({{&p1, &g1}, {&p2, &g2}});
  AdamState s;
  adam.Save(&s);
  adam2.Load(s);
  Vec q1 = p1, q2 = p2;
  adam.Step({{&p1, &g1}, {&p2, &g2}});
  adam2.Step({{&q1, &g1}, {&q2, &g2}});
  EXPECT_EQ(p1, q1);
  EXPECT_EQ(p2, q2);
}

}  // namespace
}  // namespace mtq::nn
