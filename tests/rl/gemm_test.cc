// core/nn/gemm.h: every available backend computes every transpose case,
// with leading dimensions and beta, as a plain triple loop does; an MLP's
// forward and backward agree across backends; the auto choice is one of them.
#include "core/nn/gemm.h"

#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "core/nn/mlp.h"
#include "core/nn/random.h"

namespace mtq::nn {
namespace {

// Restores Eigen after a test that switched the process's backend.
struct BackendGuard {
  ~BackendGuard() { SetGemmBackend(GemmBackend::kEigen); }
};

std::vector<float> Random(size_t n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<float> v(n);
  FillNormal(rng, v.data(), v.size());
  return v;
}

TEST(GemmTest, EveryBackendComputesEveryTransposeCaseWithStridesAndBeta) {
  const int m = 37, n = 19, k = 23, pad = 3;
  for (const GemmBackend backend : AvailableGemmBackends()) {
    for (const bool ta : {false, true}) {
      for (const bool tb : {false, true}) {
        for (const float beta : {0.f, 1.f}) {
          const int a_rows = ta ? k : m, a_cols = ta ? m : k;
          const int b_rows = tb ? n : k, b_cols = tb ? k : n;
          const int lda = a_rows + pad, ldb = b_rows + pad, ldc = m + pad;
          const auto a = Random(static_cast<size_t>(lda) * a_cols, 1);
          const auto b = Random(static_cast<size_t>(ldb) * b_cols, 2);
          auto c = Random(static_cast<size_t>(ldc) * n, 3);
          const auto c0 = c;
          GemmOn(backend, ta, tb, m, n, k, a.data(), lda, b.data(), ldb, beta, c.data(), ldc);
          for (int j = 0; j < n; ++j) {
            for (int i = 0; i < m; ++i) {
              double want = beta * c0[static_cast<size_t>(j) * ldc + i];
              for (int p = 0; p < k; ++p) {
                const float av =
                    ta ? a[static_cast<size_t>(i) * lda + p] : a[static_cast<size_t>(p) * lda + i];
                const float bv =
                    tb ? b[static_cast<size_t>(p) * ldb + j] : b[static_cast<size_t>(j) * ldb + p];
                want += static_cast<double>(av) * bv;
              }
              ASSERT_NEAR(c[static_cast<size_t>(j) * ldc + i], want, 1e-4)
                  << GemmBackendName(backend) << " ta " << ta << " tb " << tb << " beta " << beta
                  << " at " << i << "," << j;
            }
          }
          // The padding rows of C are not written.
          for (int j = 0; j < n; ++j) {
            for (int i = m; i < ldc; ++i) {
              ASSERT_EQ(c[static_cast<size_t>(j) * ldc + i], c0[static_cast<size_t>(j) * ldc + i]);
            }
          }
        }
      }
    }
  }
}

TEST(GemmTest, AnMlpAgreesAcrossBackendsAndEachIsRepeatable) {
  BackendGuard guard;
  std::mt19937_64 rng(5);
  MLP reference({39, 64, 64, 8}, /*layer_norm=*/true);
  reference.XavierInit(rng);
  const auto x = Random(39 * 32, 7);
  const auto run = [&](GemmBackend b, std::vector<float>* out, std::vector<float>* grads) {
    SetGemmBackend(b);
    MLP net = reference;
    Mat& in = net.input(32);
    std::copy(x.begin(), x.end(), in.data());
    const Mat& y = net.Forward();
    out->assign(y.data(), y.data() + y.size());
    Mat d_in;
    net.Backward(y, /*weight_grads=*/true, &d_in);
    grads->assign(net.grads().data(), net.grads().data() + net.grads().size());
  };
  std::vector<float> y0, g0;
  run(GemmBackend::kEigen, &y0, &g0);
  for (const GemmBackend b : AvailableGemmBackends()) {
    std::vector<float> y, g, y2, g2;
    run(b, &y, &g);
    run(b, &y2, &g2);
    EXPECT_EQ(y, y2) << GemmBackendName(b) << " is not repeatable";
    EXPECT_EQ(g, g2) << GemmBackendName(b) << " is not repeatable";
    for (size_t i = 0; i < y.size(); ++i) ASSERT_NEAR(y[i], y0[i], 1e-4) << GemmBackendName(b);
    for (size_t i = 0; i < g.size(); ++i) ASSERT_NEAR(g[i], g0[i], 1e-3) << GemmBackendName(b);
  }
}

TEST(GemmTest, TheFastestIsAnAvailableBackendAndSaysWhy) {
  const GemmChoice c = FastestGemm({{46, 64, 64, 8}, {50, 64, 64, 1}}, 32, 2, 0.005);
  EXPECT_TRUE(GemmAvailable(c.backend));
  for (const GemmBackend b : AvailableGemmBackends()) {
    EXPECT_NE(c.why.find(GemmBackendName(b)), std::string::npos) << c.why;
  }
  EXPECT_NE(c.why.find("46-64-64-8, 50-64-64-1"), std::string::npos) << c.why;
  GemmBackend parsed;
  EXPECT_TRUE(ParseGemmBackend("openblas", &parsed));
  EXPECT_EQ(parsed, GemmBackend::kOpenBlas);
  EXPECT_FALSE(ParseGemmBackend("mkl", &parsed));
  EXPECT_EQ(CurrentGemmBackend(), GemmBackend::kEigen) << "the default";
}

}  // namespace
}  // namespace mtq::nn
