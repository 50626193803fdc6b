#include "core/nn/gemm_bf16.h"

#include <stdexcept>

#ifdef MTQ_HAVE_DNNL_HEADERS

#include <dlfcn.h>
#include <immintrin.h>

#include <cstdint>
#include <map>
#include <memory>
#include <tuple>
#include <vector>

// Only the C API's types: the library itself is dlopen'ed, so a machine
// without libdnnl2 runs the fp32 products.
#include <oneapi/dnnl/dnnl.h>

namespace mtq::nn::bf16 {
namespace {

// The C API, resolved by dlsym (the same signatures as dnnl.h's).
struct Api {
#define MTQ_DNNL_FN(name) decltype(&::name) name = nullptr
  MTQ_DNNL_FN(dnnl_engine_create);
  MTQ_DNNL_FN(dnnl_stream_create);
  MTQ_DNNL_FN(dnnl_stream_wait);
  MTQ_DNNL_FN(dnnl_memory_desc_init_by_strides);
  MTQ_DNNL_FN(dnnl_matmul_desc_init);
  MTQ_DNNL_FN(dnnl_primitive_attr_create);
  MTQ_DNNL_FN(dnnl_primitive_attr_destroy);
  MTQ_DNNL_FN(dnnl_primitive_attr_set_post_ops);
  MTQ_DNNL_FN(dnnl_post_ops_create);
  MTQ_DNNL_FN(dnnl_post_ops_destroy);
  MTQ_DNNL_FN(dnnl_post_ops_append_sum);
  MTQ_DNNL_FN(dnnl_primitive_desc_create);
  MTQ_DNNL_FN(dnnl_primitive_desc_query);
  MTQ_DNNL_FN(dnnl_primitive_desc_destroy);
  MTQ_DNNL_FN(dnnl_primitive_create);
  MTQ_DNNL_FN(dnnl_primitive_execute);
  MTQ_DNNL_FN(dnnl_memory_create);
  MTQ_DNNL_FN(dnnl_memory_set_data_handle);
  MTQ_DNNL_FN(dnnl_get_effective_cpu_isa);
#undef MTQ_DNNL_FN
  void (*omp_set_num_threads)(int) = nullptr;  // libgomp, oneDNN's threading
  dnnl_engine_t engine = nullptr;
  std::string unavailable;  // empty: usable
};

void Check(dnnl_status_t s, const char* what) {
  if (s != dnnl_success) {
    throw std::runtime_error(std::string("oneDNN: ") + what + " failed (status " +
                             std::to_string(static_cast<int>(s)) + ")");
  }
}

template <typename F>
bool Resolve(void* h, const char* name, F* f) {
  *f = reinterpret_cast<F>(::dlsym(h, name));
  return *f != nullptr;
}

Api LoadApi() {
  Api api;
  __builtin_cpu_init();
  if (!__builtin_cpu_supports("avx512bf16")) {
    api.unavailable = "this CPU has no AVX512_BF16";
    return api;
  }
  void* h = ::dlopen("libdnnl.so.2", RTLD_NOW | RTLD_LOCAL);
  if (h == nullptr) {
    api.unavailable = "libdnnl.so.2 (Debian's libdnnl2) does not load";
    return api;
  }
  bool ok = true;
#define MTQ_DNNL_RESOLVE(name) ok = Resolve(h, #name, &api.name) && ok
  MTQ_DNNL_RESOLVE(dnnl_engine_create);
  MTQ_DNNL_RESOLVE(dnnl_stream_create);
  MTQ_DNNL_RESOLVE(dnnl_stream_wait);
  MTQ_DNNL_RESOLVE(dnnl_memory_desc_init_by_strides);
  MTQ_DNNL_RESOLVE(dnnl_matmul_desc_init);
  MTQ_DNNL_RESOLVE(dnnl_primitive_attr_create);
  MTQ_DNNL_RESOLVE(dnnl_primitive_attr_destroy);
  MTQ_DNNL_RESOLVE(dnnl_primitive_attr_set_post_ops);
  MTQ_DNNL_RESOLVE(dnnl_post_ops_create);
  MTQ_DNNL_RESOLVE(dnnl_post_ops_destroy);
  MTQ_DNNL_RESOLVE(dnnl_post_ops_append_sum);
  MTQ_DNNL_RESOLVE(dnnl_primitive_desc_create);
  MTQ_DNNL_RESOLVE(dnnl_primitive_desc_query);
  MTQ_DNNL_RESOLVE(dnnl_primitive_desc_destroy);
  MTQ_DNNL_RESOLVE(dnnl_primitive_create);
  MTQ_DNNL_RESOLVE(dnnl_primitive_execute);
  MTQ_DNNL_RESOLVE(dnnl_memory_create);
  MTQ_DNNL_RESOLVE(dnnl_memory_set_data_handle);
  MTQ_DNNL_RESOLVE(dnnl_get_effective_cpu_isa);
#undef MTQ_DNNL_RESOLVE
  // dlsym on the handle searches libdnnl's dependencies, libgomp among them.
  Resolve(h, "omp_set_num_threads", &api.omp_set_num_threads);
  if (!ok) {
    api.unavailable = "libdnnl.so.2 lacks a function of oneDNN 2.x's C API";
    return api;
  }
  const unsigned isa = api.dnnl_get_effective_cpu_isa();
  if ((isa & dnnl_cpu_isa_avx512_core_bf16) != dnnl_cpu_isa_avx512_core_bf16) {
    api.unavailable = "oneDNN's effective ISA has no avx512_core_bf16 (ONEDNN_MAX_CPU_ISA?)";
    return api;
  }
  if (api.dnnl_engine_create(&api.engine, dnnl_cpu, 0) != dnnl_success) {
    api.unavailable = "oneDNN makes no CPU engine";
  }
  return api;
}

const Api& TheApi() {
  static const Api api = LoadApi();
  return api;
}

// One matmul per shape: oneDNN's matmul is row-major dst (M x N) = src (M x
// K) weights (K x N), so the column-major C (m x n) is its row-major C^T (n x
// m) = op(B)^T op(A)^T, the transposes as strides. Operands are the dense bf16
// copies (leading dimension = their stored rows).
class Matmul {
 public:
  Matmul(const Api& api, bool ta, bool tb, int m, int n, int k, int ldc, bool accumulate)
      : api_(api) {
    const dnnl_dim_t a_rows = ta ? k : m, b_rows = tb ? n : k;
    dnnl_memory_desc_t src, wei, dst;
    const dnnl_dims_t src_dims = {n, k}, wei_dims = {k, m}, dst_dims = {n, m};
    const dnnl_dims_t src_strides = {tb ? 1 : b_rows, tb ? b_rows : 1};
    const dnnl_dims_t wei_strides = {ta ? 1 : a_rows, ta ? a_rows : 1};
    const dnnl_dims_t dst_strides = {ldc, 1};
    Check(api.dnnl_memory_desc_init_by_strides(&src, 2, src_dims, dnnl_bf16, src_strides), "src");
    Check(api.dnnl_memory_desc_init_by_strides(&wei, 2, wei_dims, dnnl_bf16, wei_strides), "wei");
    Check(api.dnnl_memory_desc_init_by_strides(&dst, 2, dst_dims, dnnl_f32, dst_strides), "dst");
    dnnl_matmul_desc_t desc;
    Check(api.dnnl_matmul_desc_init(&desc, &src, &wei, nullptr, &dst), "matmul desc");
    dnnl_primitive_attr_t attr = nullptr;
    dnnl_post_ops_t ops = nullptr;
    Check(api.dnnl_primitive_attr_create(&attr), "attr");
    if (accumulate) {  // beta = 1: C += the product
      Check(api.dnnl_post_ops_create(&ops), "post-ops");
      Check(api.dnnl_post_ops_append_sum(ops, 1.f), "sum");
      Check(api.dnnl_primitive_attr_set_post_ops(attr, ops), "set post-ops");
    }
    dnnl_primitive_desc_t pd = nullptr;
    const dnnl_status_t s = api.dnnl_primitive_desc_create(&pd, &desc, attr, api.engine, nullptr);
    if (ops != nullptr) api.dnnl_post_ops_destroy(ops);
    api.dnnl_primitive_attr_destroy(attr);
    Check(s, "matmul primitive desc");
    const char* impl = nullptr;
    if (api.dnnl_primitive_desc_query(pd, dnnl_query_impl_info_str, 0, &impl) == dnnl_success &&
        impl != nullptr) {
      impl_ = impl;
    }
    Check(api.dnnl_primitive_create(&prim_, pd), "matmul primitive");
    api.dnnl_primitive_desc_destroy(pd);
    Check(api.dnnl_memory_create(&src_, &src, api.engine, DNNL_MEMORY_NONE), "src memory");
    Check(api.dnnl_memory_create(&wei_, &wei, api.engine, DNNL_MEMORY_NONE), "wei memory");
    Check(api.dnnl_memory_create(&dst_, &dst, api.engine, DNNL_MEMORY_NONE), "dst memory");
  }
  Matmul(const Matmul&) = delete;
  Matmul& operator=(const Matmul&) = delete;
  // Process lifetime: primitives and memory objects are made once per shape
  // and thread, and freed with the process (no destroy calls at thread exit,
  // when the library's own statics may be gone).

  void Run(dnnl_stream_t stream, const void* a, const void* b, float* c) const {
    Check(api_.dnnl_memory_set_data_handle(src_, const_cast<void*>(b)), "src handle");
    Check(api_.dnnl_memory_set_data_handle(wei_, const_cast<void*>(a)), "wei handle");
    Check(api_.dnnl_memory_set_data_handle(dst_, c), "dst handle");
    const dnnl_exec_arg_t args[] = {
        {DNNL_ARG_SRC, src_}, {DNNL_ARG_WEIGHTS, wei_}, {DNNL_ARG_DST, dst_}};
    Check(api_.dnnl_primitive_execute(prim_, stream, 3, args), "matmul");
    Check(api_.dnnl_stream_wait(stream), "stream wait");
  }
  const std::string& impl() const { return impl_; }

 private:
  const Api& api_;
  dnnl_primitive_t prim_ = nullptr;
  dnnl_memory_t src_ = nullptr, wei_ = nullptr, dst_ = nullptr;
  std::string impl_;
};

// Each thread its own stream, primitives and bf16 buffers (the learner's two
// lanes run products at once), and oneDNN on that thread alone.
struct ThreadState {
  dnnl_stream_t stream = nullptr;
  std::map<std::tuple<bool, bool, int, int, int, int, bool>, std::unique_ptr<Matmul>> matmuls;
  std::vector<unsigned short> a, b;
  std::string last_impl;
};

ThreadState& State(const Api& api) {
  static thread_local ThreadState* state = nullptr;
  if (state == nullptr) {
    if (api.omp_set_num_threads != nullptr) api.omp_set_num_threads(1);
    auto* s = new ThreadState;  // see Matmul: kept to the process's end
    Check(api.dnnl_stream_create(&s->stream, api.engine, dnnl_stream_default_flags), "stream");
    state = s;
  }
  return *state;
}

__attribute__((target("avx512f,avx512bw,avx512vl,avx512bf16"))) void RoundAvx512(
    const float* src, int rows, int cols, int ld, unsigned short* dst) {
  for (int j = 0; j < cols; ++j) {
    const float* s = src + static_cast<size_t>(j) * ld;
    unsigned short* d = dst + static_cast<size_t>(j) * rows;
    int i = 0;
    for (; i + 16 <= rows; i += 16) {
      const __m256bh h = _mm512_cvtneps_pbh(_mm512_loadu_ps(s + i));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(d + i), reinterpret_cast<const __m256i&>(h));
    }
    if (i < rows) {
      const __mmask16 mask = static_cast<__mmask16>((1u << (rows - i)) - 1);
      const __m256bh h = _mm512_cvtneps_pbh(_mm512_maskz_loadu_ps(mask, s + i));
      _mm256_mask_storeu_epi16(d + i, mask, reinterpret_cast<const __m256i&>(h));
    }
  }
}

}  // namespace

const std::string& Unavailable() { return TheApi().unavailable; }

const std::string& LastImplementation() {
  static const std::string none;
  const Api& api = TheApi();
  return api.unavailable.empty() ? State(api).last_impl : none;
}

void Round(const float* src, int rows, int cols, int ld, unsigned short* dst) {
  if (!Unavailable().empty()) throw std::runtime_error("bf16: " + Unavailable());
  RoundAvx512(src, rows, cols, ld, dst);
}

void Gemm(bool trans_a, bool trans_b, int m, int n, int k, const float* a, int lda, const float* b,
          int ldb, float beta, float* c, int ldc) {
  const Api& api = TheApi();
  if (!api.unavailable.empty()) throw std::runtime_error("bf16: " + api.unavailable);
  ThreadState& t = State(api);
  const int a_rows = trans_a ? k : m, a_cols = trans_a ? m : k;
  const int b_rows = trans_b ? n : k, b_cols = trans_b ? k : n;
  t.a.resize(static_cast<size_t>(a_rows) * a_cols);
  t.b.resize(static_cast<size_t>(b_rows) * b_cols);
  RoundAvx512(a, a_rows, a_cols, lda, t.a.data());
  RoundAvx512(b, b_rows, b_cols, ldb, t.b.data());
  auto& slot = t.matmuls[{trans_a, trans_b, m, n, k, ldc, beta != 0.f}];
  if (!slot) slot = std::make_unique<Matmul>(api, trans_a, trans_b, m, n, k, ldc, beta != 0.f);
  slot->Run(t.stream, t.a.data(), t.b.data(), c);
  t.last_impl = slot->impl();
}

}  // namespace mtq::nn::bf16

#else  // !MTQ_HAVE_DNNL_HEADERS

namespace mtq::nn::bf16 {

const std::string& Unavailable() {
  static const std::string why = "built without oneDNN's C API headers (libdnnl-dev)";
  return why;
}

const std::string& LastImplementation() {
  static const std::string none;
  return none;
}

void Round(const float*, int, int, int, unsigned short*) {
  throw std::runtime_error("bf16: " + Unavailable());
}

void Gemm(bool, bool, int, int, int, const float*, int, const float*, int, float, float*, int) {
  throw std::runtime_error("bf16: " + Unavailable());
}

}  // namespace mtq::nn::bf16

#endif  // MTQ_HAVE_DNNL_HEADERS
