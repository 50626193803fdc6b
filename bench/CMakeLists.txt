# bench: mtq-bench (learning-core micro-benchmarks and the DDS transport
# benchmarks: dds-latency, dds-sink, dds-throughput).
add_executable(mtq-bench mtq_bench.cc dds_bench.cc)
mtq_target_defaults(mtq-bench)
target_compile_options(mtq-bench PRIVATE -Wno-maybe-uninitialized)
target_link_libraries(mtq-bench PRIVATE mtq_rl mtq_dds mtq_tools)
