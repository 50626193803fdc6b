// The networks' matrix products on the fastest single-precision GEMM the
// machine has: Eigen's own kernel, OpenBLAS's or BLIS's (Debian's
// libopenblas0-pthread and libblis4-pthread, loaded at run time with dlopen
// and held to one thread each, so a missing library only removes a choice).
// One backend per process, Eigen unless a service picks another (the
// learner's learner.gemm; FastestGemm times them on the update's shapes).
// A backend gives the same results run after run on one machine; different
// backends differ in the last bits (their summation orders differ).
#ifndef MTQ_CORE_NN_GEMM_H_
#define MTQ_CORE_NN_GEMM_H_

#include <string>
#include <vector>

namespace mtq::nn {

enum class GemmBackend { kEigen, kOpenBlas, kBlis };

const char* GemmBackendName(GemmBackend b);  // "eigen", "openblas", "blis"
bool ParseGemmBackend(const std::string& name, GemmBackend* b);
// Whether its library loads here (Eigen: always).
bool GemmAvailable(GemmBackend b);
std::vector<GemmBackend> AvailableGemmBackends();

// For every product from now on, on every thread. Throws std::runtime_error
// when the backend is not available.
void SetGemmBackend(GemmBackend b);
GemmBackend CurrentGemmBackend();

// C (m x n) = op(A) op(B) + beta C, column-major, with leading dimensions;
// op(A) is m x k (A^T when trans_a), op(B) k x n. beta is 0 or 1.
void Gemm(bool trans_a, bool trans_b, int m, int n, int k, const float* a, int lda, const float* b,
          int ldb, float beta, float* c, int ldc);
// The same on one given backend (the benchmarks' and FastestGemm's).
void GemmOn(GemmBackend backend, bool trans_a, bool trans_b, int m, int n, int k, const float* a,
            int lda, const float* b, int ldb, float beta, float* c, int ldc);

struct GemmChoice {
  GemmBackend backend = GemmBackend::kEigen;
  std::string why;  // the time of each backend, for the log
};
// Times every available backend on the three products of every layer of
// `mlps` (each a list of layer sizes, input first: forward W x, weight
// gradient dz x^T, input gradient W^T dz) at `batch` columns, in `rounds`
// rounds that alternate the backends, on the calling thread's CPU time, and
// returns the one with the best round.
GemmChoice FastestGemm(const std::vector<std::vector<int>>& mlps, int batch, int rounds = 5,
                       double seconds_per_round = 0.02);

// Best-of GFLOP/s of an n x n x n product on `backend` (one thread).
double SgemmPeakGflops(GemmBackend backend, int n);

}  // namespace mtq::nn

#endif  // MTQ_CORE_NN_GEMM_H_
