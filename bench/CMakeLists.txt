# bench: mtq-bench (learning-core micro-benchmarks and the DDS transport
# benchmarks: dds-latency, dds-sink, dds-throughput).
add_executable(mtq-bench mtq_bench.cc dds_bench.cc drift_bench.cc)
mtq_target_defaults(mtq-bench)
target_compile_options(mtq-bench PRIVATE -Wno-maybe-uninitialized)
target_link_libraries(mtq-bench PRIVATE mtq_rl mtq_dds mtq_tools)

# mtq-bf16-gemm-bench: bf16 GEMM on oneDNN and libxsmm against the fp32
# backends of core/nn/gemm.h (docs/bf16.md). Built only where both libraries
# are installed (Debian's libdnnl-dev and libxsmm-dev); elsewhere the build is
# unchanged. oneDNN is found by its header and library, not by
# find_package(dnnl CONFIG): Debian's dnnl-config.cmake (a build with the
# OpenCL GPU runtime) calls find_package(OpenCL REQUIRED), which fails the
# whole configure, QUIET or not, where the OpenCL headers are not installed.
find_path(DNNL_INCLUDE_DIR oneapi/dnnl/dnnl.hpp)
find_library(DNNL_LIBRARY dnnl)
find_path(LIBXSMM_INCLUDE_DIR libxsmm.h)
find_library(LIBXSMM_LIBRARY xsmm)
# libxsmm's static archive refers to a Fortran BLAS for its fallback paths;
# libxsmmnoblas stubs them (after libxsmm on the link line: static archives).
find_library(LIBXSMM_NOBLAS xsmmnoblas)
find_package(OpenMP QUIET COMPONENTS CXX)
if(DNNL_INCLUDE_DIR AND DNNL_LIBRARY AND LIBXSMM_INCLUDE_DIR AND LIBXSMM_LIBRARY
   AND LIBXSMM_NOBLAS AND OpenMP_CXX_FOUND)
  add_executable(mtq-bf16-gemm-bench bf16_gemm_bench.cc)
  mtq_target_defaults(mtq-bf16-gemm-bench)
  target_include_directories(mtq-bf16-gemm-bench PRIVATE ${DNNL_INCLUDE_DIR}
                             ${LIBXSMM_INCLUDE_DIR})
  target_compile_options(mtq-bf16-gemm-bench PRIVATE -Wno-maybe-uninitialized)
  target_link_libraries(mtq-bf16-gemm-bench PRIVATE mtq_nn ${DNNL_LIBRARY} ${LIBXSMM_LIBRARY}
                        ${LIBXSMM_NOBLAS} OpenMP::OpenMP_CXX ${CMAKE_DL_LIBS})
  message(STATUS "mtq-bf16-gemm-bench: oneDNN ${DNNL_LIBRARY}, libxsmm ${LIBXSMM_LIBRARY}")
else()
  message(STATUS "mtq-bf16-gemm-bench skipped: needs oneDNN (libdnnl-dev: ${DNNL_LIBRARY}), "
                 "libxsmm (libxsmm-dev: ${LIBXSMM_LIBRARY}) and OpenMP (${OpenMP_CXX_FOUND})")
endif()
