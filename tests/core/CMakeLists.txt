mtq_add_test(core_test SOURCES config_test.cc cli_test.cc logging_test.cc atomic_file_test.cc crc32_test.cc
                        run_path_test.cc LIBS mtq_core)
target_compile_definitions(core_test PRIVATE MTQ_TESTDATA="${CMAKE_CURRENT_SOURCE_DIR}/testdata")

mtq_add_test(dds_exchange_test SOURCES dds_exchange_test.cc LIBS mtq_tools TIMEOUT 60)
target_compile_definitions(dds_exchange_test PRIVATE MTQ_TESTDATA="${CMAKE_CURRENT_SOURCE_DIR}/testdata")

# dds.discovery on a participant's QoS (no participant made).
mtq_add_test(discovery_test SOURCES discovery_test.cc LIBS mtq_dds TIMEOUT 60)

# The reply topic's requester filter (in-process participants, no binaries).
mtq_add_test(reply_filter_test SOURCES reply_filter_test.cc LIBS mtq_dds TIMEOUT 60)
target_compile_definitions(reply_filter_test PRIVATE MTQ_REPO_ROOT="${CMAKE_SOURCE_DIR}")
mtq_add_test(status_json_test SOURCES status_json_test.cc LIBS mtq_tools TIMEOUT 30)
# The cluster tests' helpers (tests/common): counters that fail on a missing
# status row or key, unique names; no cluster.
mtq_add_test(cluster_helpers_test SOURCES cluster_helpers_test.cc LIBS mtq_tools TIMEOUT 30)
target_compile_definitions(cluster_helpers_test PRIVATE MTQ_REPO_ROOT="${CMAKE_SOURCE_DIR}")
