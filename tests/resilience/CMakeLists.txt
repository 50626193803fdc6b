# Kill and resume anything: checkpoints, replay kill -9, actor churn,
# hostile samples on every topic, config errors. The cluster tests use the
# launcher and the real binaries on loopback, each on its own DDS domain.
mtq_add_test(resilience_test SOURCES resilience_test.cc LIBS mtq_core mtq_tools mtq_actor TIMEOUT 240)
target_compile_definitions(resilience_test PRIVATE MTQ_REPO_ROOT="${CMAKE_SOURCE_DIR}")
add_dependencies(resilience_test mtq-actor mtq-replay mtq-learner mtq-discriminator mtq-status mtq-config)

mtq_add_test(fuzz_cluster_test SOURCES fuzz_cluster_test.cc LIBS mtq_tools TIMEOUT 120)
target_compile_definitions(fuzz_cluster_test PRIVATE MTQ_REPO_ROOT="${CMAKE_SOURCE_DIR}")
add_dependencies(fuzz_cluster_test mtq-actor mtq-replay mtq-learner mtq-discriminator mtq-status mtq-config)

# Every wire decoder and topic handler under a seeded mutation fuzzer, in
# process (MTQ_FUZZ_SECONDS a target; bench/fuzz.sh runs it longer).
mtq_add_test(wire_fuzz_test SOURCES wire_fuzz_test.cc
             LIBS mtq_replay_service mtq_acting mtq_rl mtq_tools mtq_dds TIMEOUT 120)
