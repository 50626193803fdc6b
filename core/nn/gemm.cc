#include "core/nn/gemm.h"

#include <dlfcn.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <stdexcept>

#include <Eigen/Core>

namespace mtq::nn {
namespace {

// cblas_sgemm's enums (cblas.h), kept here so that no BLAS header is needed
// at build time.
constexpr int kColMajor = 102, kNoTrans = 111, kTrans = 112;
using CblasSgemm = void (*)(int order, int trans_a, int trans_b, int m, int n, int k, float alpha,
                            const float* a, int lda, const float* b, int ldb, float beta, float* c,
                            int ldc);
using SetThreads = void (*)(int);

struct Library {
  CblasSgemm sgemm = nullptr;
};

// dlopen'ed once; RTLD_LOCAL keeps each library's cblas_sgemm its own.
Library Load(const std::vector<const char*>& names, const char* set_threads) {
  // OpenBLAS starts its thread pool when loaded: one thread, unless the
  // user asked for more.
  ::setenv("OPENBLAS_NUM_THREADS", "1", /*overwrite=*/0);
  for (const char* name : names) {
    void* h = ::dlopen(name, RTLD_NOW | RTLD_LOCAL);
    if (h == nullptr) continue;
    auto sgemm = reinterpret_cast<CblasSgemm>(::dlsym(h, "cblas_sgemm"));
    if (sgemm == nullptr) continue;
    if (auto threads = reinterpret_cast<SetThreads>(::dlsym(h, set_threads))) threads(1);
    return {sgemm};
  }
  return {};
}

const Library& OpenBlas() {
  static const Library lib =
      Load({"libopenblas.so.0", "/usr/lib/x86_64-linux-gnu/openblas-pthread/libopenblas.so.0"},
           "openblas_set_num_threads");
  return lib;
}

const Library& Blis() {
  static const Library lib =
      Load({"libblis.so.4", "/usr/lib/x86_64-linux-gnu/blis-pthread/libblis.so.4"},
           "bli_thread_set_num_threads");
  return lib;
}

std::atomic<GemmBackend> g_backend{GemmBackend::kEigen};

void EigenGemm(bool trans_a, bool trans_b, int m, int n, int k, const float* a, int lda,
               const float* b, int ldb, float beta, float* c, int ldc) {
  using Stride = Eigen::OuterStride<>;
  using CMap = Eigen::Map<const Eigen::MatrixXf, 0, Stride>;
  Eigen::Map<Eigen::MatrixXf, 0, Stride> C(c, m, n, Stride(ldc));
  const CMap A(a, trans_a ? k : m, trans_a ? m : k, Stride(lda));
  const CMap B(b, trans_b ? n : k, trans_b ? k : n, Stride(ldb));
  // Four spelled-out cases: Eigen picks its kernel from the expression type.
  if (beta == 0.f) {
    if (!trans_a && !trans_b) C.noalias() = A * B;
    if (!trans_a && trans_b) C.noalias() = A * B.transpose();
    if (trans_a && !trans_b) C.noalias() = A.transpose() * B;
    if (trans_a && trans_b) C.noalias() = A.transpose() * B.transpose();
  } else {
    if (!trans_a && !trans_b) C.noalias() += A * B;
    if (!trans_a && trans_b) C.noalias() += A * B.transpose();
    if (trans_a && !trans_b) C.noalias() += A.transpose() * B;
    if (trans_a && trans_b) C.noalias() += A.transpose() * B.transpose();
  }
}

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

const char* GemmBackendName(GemmBackend b) {
  switch (b) {
    case GemmBackend::kOpenBlas:
      return "openblas";
    case GemmBackend::kBlis:
      return "blis";
    case GemmBackend::kEigen:
      break;
  }
  return "eigen";
}

bool ParseGemmBackend(const std::string& name, GemmBackend* b) {
  for (GemmBackend x : {GemmBackend::kEigen, GemmBackend::kOpenBlas, GemmBackend::kBlis}) {
    if (name == GemmBackendName(x)) {
      *b = x;
      return true;
    }
  }
  return false;
}

bool GemmAvailable(GemmBackend b) {
  switch (b) {
    case GemmBackend::kOpenBlas:
      return OpenBlas().sgemm != nullptr;
    case GemmBackend::kBlis:
      return Blis().sgemm != nullptr;
    case GemmBackend::kEigen:
      break;
  }
  return true;
}

std::vector<GemmBackend> AvailableGemmBackends() {
  std::vector<GemmBackend> out;
  for (GemmBackend b : {GemmBackend::kEigen, GemmBackend::kOpenBlas, GemmBackend::kBlis}) {
    if (GemmAvailable(b)) out.push_back(b);
  }
  return out;
}

void SetGemmBackend(GemmBackend b) {
  if (!GemmAvailable(b)) {
    throw std::runtime_error(std::string("gemm backend ") + GemmBackendName(b) +
                             " is not available (its library did not load)");
  }
  g_backend = b;
}

GemmBackend CurrentGemmBackend() { return g_backend.load(std::memory_order_relaxed); }

void GemmOn(GemmBackend backend, bool trans_a, bool trans_b, int m, int n, int k, const float* a,
            int lda, const float* b, int ldb, float beta, float* c, int ldc) {
  if (m == 0 || n == 0) return;
  if (backend == GemmBackend::kEigen || k == 0) {
    EigenGemm(trans_a, trans_b, m, n, k, a, lda, b, ldb, beta, c, ldc);
    return;
  }
  const Library& lib = backend == GemmBackend::kOpenBlas ? OpenBlas() : Blis();
  lib.sgemm(kColMajor, trans_a ? kTrans : kNoTrans, trans_b ? kTrans : kNoTrans, m, n, k, 1.f, a,
            lda, b, ldb, beta, c, ldc);
}

void Gemm(bool trans_a, bool trans_b, int m, int n, int k, const float* a, int lda, const float* b,
          int ldb, float beta, float* c, int ldc) {
  GemmOn(CurrentGemmBackend(), trans_a, trans_b, m, n, k, a, lda, b, ldb, beta, c, ldc);
}

GemmChoice FastestGemm(int hidden, int batch, double seconds_each) {
  const int h = std::max(1, hidden), n = std::max(1, batch);
  const Eigen::MatrixXf W = Eigen::MatrixXf::Random(h, h), x = Eigen::MatrixXf::Random(h, n);
  Eigen::MatrixXf y(h, n), dW(h, h), dx(h, n);
  GemmChoice best;
  double best_s = 0;
  for (GemmBackend b : AvailableGemmBackends()) {
    const auto update = [&] {
      GemmOn(b, false, false, h, n, h, W.data(), h, x.data(), h, 0.f, y.data(), h);
      GemmOn(b, false, true, h, h, n, y.data(), h, x.data(), h, 0.f, dW.data(), h);
      GemmOn(b, true, false, h, n, h, W.data(), h, y.data(), h, 0.f, dx.data(), h);
    };
    update();  // warm (packing buffers, first-call setup)
    int reps = 0;
    const auto t0 = std::chrono::steady_clock::now();
    do {
      update();
      ++reps;
    } while (Seconds(t0) < seconds_each);
    const double s = Seconds(t0) / reps;
    char line[96];
    std::snprintf(line, sizeof line, "%s%s %.1f us", best.why.empty() ? "" : ", ",
                  GemmBackendName(b), s * 1e6);
    best.why += line;
    if (best_s == 0 || s < best_s) {
      best_s = s;
      best.backend = b;
    }
  }
  best.why = "per update's three " + std::to_string(h) + "x" + std::to_string(h) + "x" +
             std::to_string(n) + " products: " + best.why;
  return best;
}

double SgemmPeakGflops(GemmBackend backend, int n) {
  const Eigen::MatrixXf A = Eigen::MatrixXf::Random(n, n), B = Eigen::MatrixXf::Random(n, n);
  Eigen::MatrixXf C(n, n);
  const auto product = [&] {
    GemmOn(backend, false, false, n, n, n, A.data(), n, B.data(), n, 0.f, C.data(), n);
  };
  product();
  double best = 0;
  for (int rep = 0; rep < 7; ++rep) {
    const int iters = 40;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < iters; ++i) product();
    best = std::max(best, 2.0 * n * n * n * iters / Seconds(t0) / 1e9);
  }
  return best;
}

}  // namespace mtq::nn
