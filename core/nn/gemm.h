// The networks' matrix products: in fp32 on Eigen's own kernel, OpenBLAS's or
// BLIS's (Debian's libopenblas0-pthread and libblis4-pthread), or with bf16
// inputs on oneDNN (libdnnl2, where the CPU has AVX512_BF16: both operands
// rounded to bf16, fp32 accumulation and output; weights, gradients and
// optimizer state stay fp32). Libraries are loaded at run time with dlopen
// and held to one thread each, so a missing one only removes a choice.
// One backend per process, Eigen unless a service picks another (the
// learner's learner.gemm, a life's single_life.precision; FastestGemm times
// the fp32 ones on the update's shapes). A backend gives the same results
// run after run on one machine; fp32 backends differ in the last bits (their
// summation orders differ), bf16 by about 2e-3 relative per product.
#ifndef MTQ_CORE_NN_GEMM_H_
#define MTQ_CORE_NN_GEMM_H_

#include <string>
#include <vector>

namespace mtq::nn {

enum class GemmBackend { kEigen, kOpenBlas, kBlis, kOneDnnBf16 };

// "eigen", "openblas", "blis", "onednn-bf16"
const char* GemmBackendName(GemmBackend b);
bool ParseGemmBackend(const std::string& name, GemmBackend* b);
bool GemmIsBf16(GemmBackend b);
// Whether it runs here (Eigen: always; the others: their library loads, and
// for bf16 the CPU and oneDNN's effective ISA have AVX512_BF16).
bool GemmAvailable(GemmBackend b);
// Why not ("" when available), for errors and logs.
std::string GemmUnavailableWhy(GemmBackend b);
// The fp32 backends that run here: what auto and FastestGemm choose among
// (bf16 changes the numerics, so it is only ever asked for).
std::vector<GemmBackend> AvailableGemmBackends();

// A precision's backend: "fp32" Eigen; "bf16" oneDNN bf16, false (and why)
// where it does not run; "auto" bf16 where it runs, else Eigen (why says
// which and, on fallback, why). False for any other name.
bool GemmForPrecision(const std::string& precision, GemmBackend* b, std::string* why);
// "bf16" or "fp32": what a result row records.
const char* GemmPrecision(GemmBackend b);

// For every product from now on, on every thread. Throws std::runtime_error
// when the backend is not available.
void SetGemmBackend(GemmBackend b);
GemmBackend CurrentGemmBackend();

// C (m x n) = op(A) op(B) + beta C, column-major, with leading dimensions;
// op(A) is m x k (A^T when trans_a), op(B) k x n. beta is 0 or 1. On
// bf16, products with m = 1 or n = 1 (GEMVs, where oneDNN loses to Eigen)
// run on Eigen fp32.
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
