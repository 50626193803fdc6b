# storage: what lands on disk (library mtq_storage, namespace mtq::storage):
# the write-ahead log and its records, dataset and prior files, the actor's
# batch log, single-life result rows. Depends on core and tasks (a life's row
# starts from its task's layout).
add_library(mtq_storage STATIC
  wal.cc
  wal_record.cc
  dataset.cc
  batch_log.cc
  life_result.cc
  demo_file.cc
)
mtq_target_defaults(mtq_storage)
target_link_libraries(mtq_storage PUBLIC mtq_core mtq_dds mtq_tasks mtq_proto spdlog::spdlog Threads::Threads)
