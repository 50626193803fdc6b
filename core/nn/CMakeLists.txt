# core/nn: float32 neural networks on Eigen (dense, ReLU, MLP, tanh-Gaussian
# head, Adam, clipping, Polyak, Protobuf serialisation); their products on
# Eigen, OpenBLAS or BLIS in fp32, or oneDNN in bf16 (gemm.h: the libraries
# are dlopen'ed; oneDNN's C API header is needed at build time only, from
# libdnnl-dev, and without it the bf16 backend says so at run time).
add_library(mtq_nn STATIC
  gemm.cc
  gemm_bf16.cc
  mlp.cc
  optim.cc
  serialize.cc
  tanh_gaussian.cc
  two_lanes.cc
)
mtq_target_defaults(mtq_nn)
find_path(MTQ_DNNL_C_INCLUDE_DIR oneapi/dnnl/dnnl.h)
if(MTQ_DNNL_C_INCLUDE_DIR)
  target_include_directories(mtq_nn SYSTEM PRIVATE ${MTQ_DNNL_C_INCLUDE_DIR})
  set_source_files_properties(gemm_bf16.cc PROPERTIES COMPILE_DEFINITIONS MTQ_HAVE_DNNL_HEADERS)
else()
  message(STATUS "bf16 products (onednn-bf16) not built: no oneapi/dnnl/dnnl.h (libdnnl-dev)")
endif()
# GCC 12 false positives inside Eigen's AVX-512 intrinsics.
target_compile_options(mtq_nn PRIVATE -Wno-maybe-uninitialized)
target_link_libraries(mtq_nn PUBLIC mtq_proto Eigen3::Eigen Threads::Threads ${CMAKE_DL_LIBS})
# Eigen's GEMM takes its packing buffers from the stack below this size (and
# from malloc above): 2 MiB keeps the 256-wide products allocation-free.
target_compile_definitions(mtq_nn PUBLIC EIGEN_STACK_ALLOCATION_LIMIT=2097152)
set_target_properties(mtq_nn PROPERTIES POSITION_INDEPENDENT_CODE ON)

