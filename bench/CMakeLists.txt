# bench: mtq-bench (learning-core micro-benchmarks); more benchmarks may follow below.
add_executable(mtq-bench mtq_bench.cc)
mtq_target_defaults(mtq-bench)
target_compile_options(mtq-bench PRIVATE -Wno-maybe-uninitialized)
target_link_libraries(mtq-bench PRIVATE mtq_sac)
