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

#include "core/cpu_time.h"
#include "core/nn/gemm_bf16.h"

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
    case GemmBackend::kOneDnnBf16:
      return "onednn-bf16";
    case GemmBackend::kEigen:
      break;
  }
  return "eigen";
}

bool ParseGemmBackend(const std::string& name, GemmBackend* b) {
  for (GemmBackend x : {GemmBackend::kEigen, GemmBackend::kOpenBlas, GemmBackend::kBlis,
                        GemmBackend::kOneDnnBf16}) {
    if (name == GemmBackendName(x)) {
      *b = x;
      return true;
    }
  }
  return false;
}

bool GemmIsBf16(GemmBackend b) { return b == GemmBackend::kOneDnnBf16; }

const char* GemmPrecision(GemmBackend b) { return GemmIsBf16(b) ? "bf16" : "fp32"; }

std::string GemmUnavailableWhy(GemmBackend b) {
  switch (b) {
    case GemmBackend::kOpenBlas:
      return OpenBlas().sgemm != nullptr ? "" : "libopenblas.so.0 does not load";
    case GemmBackend::kBlis:
      return Blis().sgemm != nullptr ? "" : "libblis.so.4 does not load";
    case GemmBackend::kOneDnnBf16:
      return bf16::Unavailable();
    case GemmBackend::kEigen:
      break;
  }
  return "";
}

bool GemmAvailable(GemmBackend b) { return GemmUnavailableWhy(b).empty(); }

bool GemmForPrecision(const std::string& precision, GemmBackend* b, std::string* why) {
  const std::string bf16_why = GemmUnavailableWhy(GemmBackend::kOneDnnBf16);
  if (precision == "fp32") {
    *b = GemmBackend::kEigen;
    *why = "fp32 (eigen)";
  } else if (precision == "bf16" || precision == "auto") {
    if (bf16_why.empty()) {
      *b = GemmBackend::kOneDnnBf16;
      *why = "bf16 (onednn-bf16" + std::string(precision == "auto" ? ", auto" : "") + ")";
    } else if (precision == "auto") {
      *b = GemmBackend::kEigen;
      *why = "fp32 (eigen, auto: no bf16 here, " + bf16_why + ")";
    } else {
      *why = "bf16 does not run here: " + bf16_why;
      return false;
    }
  } else {
    *why = "'" + precision + "' is not fp32, bf16 or auto";
    return false;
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
                             " is not available: " + GemmUnavailableWhy(b));
  }
  g_backend = b;
}

GemmBackend CurrentGemmBackend() { return g_backend.load(std::memory_order_relaxed); }

void GemmOn(GemmBackend backend, bool trans_a, bool trans_b, int m, int n, int k, const float* a,
            int lda, const float* b, int ldb, float beta, float* c, int ldc) {
  if (m == 0 || n == 0) return;
  const bool gemv = m == 1 || n == 1;
  if (backend == GemmBackend::kEigen || k == 0 || (backend == GemmBackend::kOneDnnBf16 && gemv)) {
    EigenGemm(trans_a, trans_b, m, n, k, a, lda, b, ldb, beta, c, ldc);
    return;
  }
  if (backend == GemmBackend::kOneDnnBf16) {
    bf16::Gemm(trans_a, trans_b, m, n, k, a, lda, b, ldb, beta, c, ldc);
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

GemmChoice FastestGemm(const std::vector<std::vector<int>>& mlps, int batch, int rounds,
                       double seconds_per_round) {
  const int n = std::max(1, batch);
  // Every layer (in -> out) of every network: forward W x, weight gradient
  // dz x^T, input gradient W^T dz, on buffers as large as the largest layer.
  struct Layer {
    int in, out;
  };
  std::vector<Layer> layers;
  size_t w_max = 1, x_max = 1;
  for (const auto& sizes : mlps) {
    for (size_t i = 0; i + 1 < sizes.size(); ++i) {
      const int in = std::max(1, sizes[i]), out = std::max(1, sizes[i + 1]);
      layers.push_back({in, out});
      w_max = std::max(w_max, static_cast<size_t>(in) * out);
      x_max = std::max(x_max, static_cast<size_t>(std::max(in, out)) * n);
    }
  }
  const Eigen::VectorXf w = Eigen::VectorXf::Random(static_cast<Eigen::Index>(w_max));
  const Eigen::VectorXf x = Eigen::VectorXf::Random(static_cast<Eigen::Index>(x_max));
  Eigen::VectorXf y(static_cast<Eigen::Index>(x_max)), dw(static_cast<Eigen::Index>(w_max));
  const auto products = [&](GemmBackend b) {
    for (const Layer& l : layers) {
      GemmOn(b, false, false, l.out, n, l.in, w.data(), l.out, x.data(), l.in, 0.f, y.data(),
             l.out);
      GemmOn(b, false, true, l.out, l.in, n, x.data(), l.out, x.data(), l.in, 0.f, dw.data(),
             l.out);
      GemmOn(b, true, false, l.in, n, l.out, w.data(), l.out, x.data(), l.out, 0.f, y.data(), l.in);
    }
  };
  // Rounds alternate the backends and each keeps its best round, on this
  // thread's CPU time: another process's burst on the machine (a replay
  // server recording demonstrations) then favours none of them.
  const std::vector<GemmBackend> backends = AvailableGemmBackends();
  std::vector<double> best(backends.size(), 0);
  for (const GemmBackend b : backends) products(b);  // warm: packing buffers, first-call setup
  for (int r = 0; r < std::max(1, rounds); ++r) {
    for (size_t i = 0; i < backends.size(); ++i) {
      int reps = 0;
      const double t0 = ThreadCpuSeconds();
      do {
        products(backends[i]);
        ++reps;
      } while (ThreadCpuSeconds() - t0 < seconds_per_round);
      const double per = (ThreadCpuSeconds() - t0) / reps;
      if (best[i] == 0 || per < best[i]) best[i] = per;
    }
  }
  GemmChoice choice;
  std::string times;
  for (size_t i = 0; i < backends.size(); ++i) {
    char item[64];
    std::snprintf(item, sizeof item, "%s%s %.1f us", times.empty() ? "" : ", ",
                  GemmBackendName(backends[i]), best[i] * 1e6);
    times += item;
  }
  size_t fastest = 0;
  for (size_t i = 1; i < backends.size(); ++i) {
    if (best[i] < best[fastest]) fastest = i;
  }
  choice.backend = backends[fastest];
  std::string shapes;
  for (const auto& sizes : mlps) {
    shapes += shapes.empty() ? "" : ", ";
    for (size_t i = 0; i < sizes.size(); ++i) shapes += (i ? "-" : "") + std::to_string(sizes[i]);
  }
  choice.why = "on the update's products (layers " + shapes + ", batch " + std::to_string(n) +
               "; thread CPU time, best of " + std::to_string(std::max(1, rounds)) +
               " alternating rounds): " + times;
  return choice;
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
