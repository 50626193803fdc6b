// bf16 products on oneDNN (Debian's libdnnl.so.2, dlopen'ed): both operands
// rounded to bf16 (round to nearest even), fp32 accumulation and output. The
// implementation of gemm.h's kOneDnnBf16; nothing else includes it.
#ifndef MTQ_CORE_NN_GEMM_BF16_H_
#define MTQ_CORE_NN_GEMM_BF16_H_

#include <string>

namespace mtq::nn::bf16 {

// Empty when bf16 products run here: the CPU has AVX512_BF16, the library
// loads and its effective ISA (ONEDNN_MAX_CPU_ISA lowers it) includes
// avx512_core_bf16. Otherwise why not, for the log. Decided once a process.
const std::string& Unavailable();

// oneDNN's implementation of the last product this thread ran on it, e.g.
// "brg:avx512_core_bf16" ("" before the first).
const std::string& LastImplementation();

// gemm.h's Gemm contract, every shape in bf16 (gemm.cc keeps the m = 1 and
// n = 1 products, where oneDNN loses to Eigen, on Eigen fp32). Requires
// Unavailable() empty.
void Gemm(bool trans_a, bool trans_b, int m, int n, int k, const float* a, int lda, const float* b,
          int ldb, float beta, float* c, int ldc);

// fp32 -> bf16, round to nearest even, as the products' inputs are rounded
// (vcvtneps2bf16): the rows x cols column-major matrix at `src` (leading
// dimension ld) to `dst`, dense. Requires Unavailable() empty.
void Round(const float* src, int rows, int cols, int ld, unsigned short* dst);

}  // namespace mtq::nn::bf16

#endif  // MTQ_CORE_NN_GEMM_BF16_H_
