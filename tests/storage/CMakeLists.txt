# Unit tests of mtq_storage: WAL and its records, dataset and prior files, the
# actor's batch log.
mtq_add_test(storage_test SOURCES wal_test.cc dataset_test.cc demo_file_test.cc batch_log_test.cc
             LIBS mtq_storage mtq_dds TIMEOUT 60)
target_compile_definitions(storage_test PRIVATE MTQ_REPO_ROOT="${CMAKE_SOURCE_DIR}")
# A flushed record reaches the disk: the WAL's fdatasync seen under strace.
add_test(NAME wal_flush_calls_fdatasync
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/wal_syncs.sh $<TARGET_FILE:storage_test>)
set_tests_properties(wal_flush_calls_fdatasync PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60)
