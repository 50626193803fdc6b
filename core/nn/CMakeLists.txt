# core/nn: float32 neural networks on Eigen (dense, ReLU, MLP, tanh-Gaussian
# head, Adam, clipping, Polyak, Protobuf serialisation); their products on
# Eigen, OpenBLAS or BLIS (gemm.h: the BLAS libraries are dlopen'ed).
add_library(mtq_nn STATIC
  gemm.cc
  mlp.cc
  optim.cc
  serialize.cc
  tanh_gaussian.cc
  two_lanes.cc
)
mtq_target_defaults(mtq_nn)
# GCC 12 false positives inside Eigen's AVX-512 intrinsics.
target_compile_options(mtq_nn PRIVATE -Wno-maybe-uninitialized)
target_link_libraries(mtq_nn PUBLIC mtq_proto Eigen3::Eigen Threads::Threads ${CMAKE_DL_LIBS})
# Eigen's GEMM takes its packing buffers from the stack below this size (and
# from malloc above): 2 MiB keeps the 256-wide products allocation-free.
target_compile_definitions(mtq_nn PUBLIC EIGEN_STACK_ALLOCATION_LIMIT=2097152)
set_target_properties(mtq_nn PROPERTIES POSITION_INDEPENDENT_CODE ON)

