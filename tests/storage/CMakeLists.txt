# Unit tests of mtq_storage: WAL and its records, dataset and prior files, the
# actor's batch log.
mtq_add_test(storage_test SOURCES wal_test.cc dataset_test.cc demo_file_test.cc batch_log_test.cc
             LIBS mtq_storage mtq_dds TIMEOUT 60)
target_compile_definitions(storage_test PRIVATE MTQ_REPO_ROOT="${CMAKE_SOURCE_DIR}")
