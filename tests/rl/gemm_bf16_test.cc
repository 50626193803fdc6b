// core/nn/gemm.h's bf16 backend (onednn-bf16): it runs where the CPU has
// AVX512_BF16 and is not silently fp32; every product kind equals the exact
// product of the bf16-rounded inputs and stays within bf16's error of fp32;
// its bits repeat, on two threads at once too; and where the ISA is lowered
// (ONEDNN_MAX_CPU_ISA, as on a CPU without AVX512_BF16) auto falls back to
// fp32's own bits.
#include "core/nn/gemm_bf16.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/nn/gemm.h"
#include "core/nn/random.h"

namespace mtq::nn {
namespace {

std::vector<float> Random(size_t n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<float> v(n);
  FillNormal(rng, v.data(), v.size());
  return v;
}

// bf16 by round to nearest even, by hand (the reference for bf16::Round).
float RoundBf16(float x) {
  uint32_t u;
  std::memcpy(&u, &x, 4);
  u = (u + 0x7fff + ((u >> 16) & 1)) & 0xffff0000u;
  float y;
  std::memcpy(&y, &u, 4);
  return y;
}

// Whether this machine should run bf16 products, from facts the backend does
// not read itself: /proc/cpuinfo, the library's file, the ISA override.
bool Bf16Expected(std::string* why) {
  FILE* f = std::fopen("/proc/cpuinfo", "r");
  bool flag = false;
  char line[8192];
  while (f != nullptr && std::fgets(line, sizeof line, f) != nullptr) {
    if (std::strncmp(line, "flags", 5) == 0 && std::strstr(line, " avx512_bf16") != nullptr) {
      flag = true;
    }
  }
  if (f != nullptr) std::fclose(f);
  const char* isa = std::getenv("ONEDNN_MAX_CPU_ISA");
  if (!flag) *why = "no avx512_bf16 in /proc/cpuinfo";
  if (isa != nullptr && std::string(isa) != "ALL") *why = std::string("ONEDNN_MAX_CPU_ISA=") + isa;
  if (::access("/usr/lib/x86_64-linux-gnu/libdnnl.so.2", R_OK) != 0) *why = "no libdnnl.so.2";
  return why->empty();
}

struct Case {
  bool ta, tb;
  int m, n, k;
};

// op(A) op(B) + beta C, with padded leading dimensions, on `backend`; and
// the exact (double) product of the operands rounded by `round`.
struct Result {
  std::vector<float> c, exact_rounded, exact;
};
Result Product(const Case& s, float beta, GemmBackend backend) {
  const int pad = 3, a_rows = s.ta ? s.k : s.m, a_cols = s.ta ? s.m : s.k;
  const int b_rows = s.tb ? s.n : s.k, b_cols = s.tb ? s.k : s.n;
  const int lda = a_rows + pad, ldb = b_rows + pad, ldc = s.m + pad;
  const auto a = Random(static_cast<size_t>(lda) * a_cols, 1);
  const auto b = Random(static_cast<size_t>(ldb) * b_cols, 2);
  Result r;
  r.c = Random(static_cast<size_t>(ldc) * s.n, 3);
  const auto c0 = r.c;
  GemmOn(backend, s.ta, s.tb, s.m, s.n, s.k, a.data(), lda, b.data(), ldb, beta, r.c.data(), ldc);
  r.exact = r.exact_rounded = c0;  // the padding rows stay as they were
  for (int j = 0; j < s.n; ++j) {
    for (int i = 0; i < s.m; ++i) {
      double want = beta * c0[static_cast<size_t>(j) * ldc + i], want_r = want;
      for (int p = 0; p < s.k; ++p) {
        const float av =
            s.ta ? a[static_cast<size_t>(i) * lda + p] : a[static_cast<size_t>(p) * lda + i];
        const float bv =
            s.tb ? b[static_cast<size_t>(p) * ldb + j] : b[static_cast<size_t>(j) * ldb + p];
        want += static_cast<double>(av) * bv;
        want_r += static_cast<double>(RoundBf16(av)) * RoundBf16(bv);
      }
      r.exact[static_cast<size_t>(j) * ldc + i] = static_cast<float>(want);
      r.exact_rounded[static_cast<size_t>(j) * ldc + i] = static_cast<float>(want_r);
    }
  }
  return r;
}

double MaxAbs(const std::vector<float>& v) {
  double m = 0;
  for (float x : v) m = std::max(m, static_cast<double>(std::fabs(x)));
  return m;
}

double MaxDiff(const std::vector<float>& a, const std::vector<float>& b) {
  double m = 0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, std::fabs(double{a[i]} - b[i]));
  return m;
}

TEST(GemmBf16, RunsWhereTheCpuHasAvx512Bf16) {
  std::string why;
  const bool expected = Bf16Expected(&why);
  EXPECT_EQ(GemmAvailable(GemmBackend::kOneDnnBf16), expected)
      << "expected " << (expected ? "bf16" : "fp32: " + why) << "; the backend says '"
      << GemmUnavailableWhy(GemmBackend::kOneDnnBf16) << "'";
  GemmBackend parsed;
  ASSERT_TRUE(ParseGemmBackend("onednn-bf16", &parsed));
  EXPECT_TRUE(GemmIsBf16(parsed));
  EXPECT_STREQ(GemmPrecision(parsed), "bf16");
  EXPECT_STREQ(GemmPrecision(GemmBackend::kEigen), "fp32");
  for (const GemmBackend b : AvailableGemmBackends()) {
    EXPECT_FALSE(GemmIsBf16(b)) << "auto must choose among fp32 backends only";
  }
}

TEST(GemmBf16, EveryProductKindIsTheRoundedInputsExactProduct) {
  if (!GemmAvailable(GemmBackend::kOneDnnBf16)) {
    GTEST_SKIP() << "no bf16 here: " << GemmUnavailableWhy(GemmBackend::kOneDnnBf16);
  }
  // NN, NT, TN, TT; odd k; k = 1; the learner's shapes' kinds.
  const std::vector<Case> cases = {{false, false, 37, 19, 23}, {false, true, 33, 40, 17},
                                   {true, false, 40, 21, 29},  {true, true, 18, 25, 31},
                                   {false, false, 64, 32, 1},  {true, false, 256, 64, 8}};
  for (const Case& s : cases) {
    for (const float beta : {0.f, 1.f}) {
      const Result r = Product(s, beta, GemmBackend::kOneDnnBf16);
      const double scale = MaxAbs(r.exact);
      const std::string what = "ta " + std::to_string(s.ta) + " tb " + std::to_string(s.tb) +
                               " m " + std::to_string(s.m) + " k " + std::to_string(s.k) +
                               " beta " + std::to_string(beta);
      // The whole error is the inputs' rounding: accumulation is fp32.
      EXPECT_LT(MaxDiff(r.c, r.exact_rounded), 2e-6 * scale) << what;
      EXPECT_LT(MaxDiff(r.c, r.exact), 1e-2 * scale) << what;
      // Not fp32 in disguise: the fp32 product is closer to the exact one.
      const Result f = Product(s, beta, GemmBackend::kEigen);
      EXPECT_GT(MaxDiff(r.c, r.exact), 10 * MaxDiff(f.c, f.exact)) << what;
      EXPECT_FALSE(bf16::LastImplementation().empty()) << what;
    }
  }
  // GEMVs (m = 1, n = 1) stay on Eigen fp32: its bits exactly.
  for (const Case& s : {Case{false, false, 1, 30, 20}, Case{true, false, 20, 1, 30}}) {
    EXPECT_EQ(Product(s, 0.f, GemmBackend::kOneDnnBf16).c, Product(s, 0.f, GemmBackend::kEigen).c);
  }
}

TEST(GemmBf16, RoundIsRoundToNearestEven) {
  if (!GemmAvailable(GemmBackend::kOneDnnBf16)) {
    GTEST_SKIP() << "no bf16 here: " << GemmUnavailableWhy(GemmBackend::kOneDnnBf16);
  }
  // 19 rows (a masked tail) of 3 columns at leading dimension 21.
  auto x = Random(21 * 3, 9);
  x[0] = 1.00390625f;  // halfway between bf16 1 and 1.0078125: to even (1)
  x[1] = 1.01171875f;  // halfway between 1.0078125 and 1.015625: to even (1.015625)
  std::vector<unsigned short> out(19 * 3);
  bf16::Round(x.data(), 19, 3, 21, out.data());
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 19; ++i) {
      const uint32_t bits = static_cast<uint32_t>(out[j * 19 + i]) << 16;
      float y;
      std::memcpy(&y, &bits, 4);
      EXPECT_EQ(y, RoundBf16(x[j * 21 + i])) << i << "," << j;
    }
  }
  EXPECT_EQ(RoundBf16(x[0]), 1.f);
  EXPECT_EQ(RoundBf16(x[1]), 1.015625f);
}

TEST(GemmBf16, ItsBitsRepeatAlsoOnTwoThreadsAtOnce) {
  if (!GemmAvailable(GemmBackend::kOneDnnBf16)) {
    GTEST_SKIP() << "no bf16 here: " << GemmUnavailableWhy(GemmBackend::kOneDnnBf16);
  }
  const Case s{true, false, 256, 64, 256};
  const std::vector<float> first = Product(s, 0.f, GemmBackend::kOneDnnBf16).c;
  // A learner's dense layer (leading dimensions = rows) runs oneDNN's
  // AVX512_BF16 kernels (docs/bf16.md); padded ones may run its gemm:jit.
  const auto w = Random(256 * 256, 4), x = Random(256 * 64, 5);
  std::vector<float> y(256 * 64);
  GemmOn(GemmBackend::kOneDnnBf16, false, false, 256, 64, 256, w.data(), 256, x.data(), 256, 0.f,
         y.data(), 256);
  EXPECT_EQ(bf16::LastImplementation(), "brg:avx512_core_bf16");
  std::vector<float> t1, t2;
  std::thread a([&] { t1 = Product(s, 0.f, GemmBackend::kOneDnnBf16).c; });
  std::thread b([&] { t2 = Product(s, 0.f, GemmBackend::kOneDnnBf16).c; });
  a.join();
  b.join();
  EXPECT_EQ(first, t1);
  EXPECT_EQ(first, t2);
}

// What GemmForPrecision says, run in this process and in a child whose
// oneDNN may not use AVX512_BF16 (what an AVX-512 CPU without it meets).
TEST(GemmBf16, AutoIsBf16WhereItRunsAndFp32ElseWithFp32sBits) {
  std::string expect_why;
  const bool expected = Bf16Expected(&expect_why);
  GemmBackend b;
  std::string why;
  ASSERT_TRUE(GemmForPrecision("auto", &b, &why));
  EXPECT_EQ(GemmIsBf16(b), expected) << why;
  EXPECT_EQ(GemmForPrecision("bf16", &b, &why), expected) << why;
  ASSERT_TRUE(GemmForPrecision("fp32", &b, &why));
  EXPECT_EQ(b, GemmBackend::kEigen);
  EXPECT_FALSE(GemmForPrecision("fp16", &b, &why));
  EXPECT_NE(why.find("'fp16' is not fp32, bf16 or auto"), std::string::npos) << why;
  if (!expected) {
    ASSERT_TRUE(GemmForPrecision("auto", &b, &why));
    EXPECT_NE(why.find("no bf16 here"), std::string::npos) << why;
    const Case s{false, true, 40, 30, 20};
    EXPECT_EQ(Product(s, 0.f, b).c, Product(s, 0.f, GemmBackend::kEigen).c);
  }
  if (std::getenv("ONEDNN_MAX_CPU_ISA") != nullptr) return;  // the child
  // The child: the same test with oneDNN held to avx512_core.
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::setenv("ONEDNN_MAX_CPU_ISA", "AVX512_CORE", 1);
    ::execl("/proc/self/exe", "gemm_bf16_child",
            "--gtest_filter=GemmBf16.AutoIsBf16WhereItRunsAndFp32ElseWithFp32sBits", nullptr);
    ::_exit(127);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "the child with ONEDNN_MAX_CPU_ISA=AVX512_CORE failed";
}

}  // namespace
}  // namespace mtq::nn
