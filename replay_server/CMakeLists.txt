# replay_server: the replay and prior-data server.
#   mtq_replay: the transport-free logic (tables, selector, rate limiter,
#   ReplayStore over storage's WAL and datasets), tested in tests/replay/.
add_library(mtq_replay STATIC
  table.cc
  rate_limiter.cc
  replay_store.cc
  seq_ledger.cc
)
mtq_target_defaults(mtq_replay)
target_link_libraries(mtq_replay PUBLIC mtq_storage mtq_core mtq_proto spdlog::spdlog Threads::Threads)

# The DDS service and the process.
add_library(mtq_replay_service STATIC replay_service.cc request_check.cc)
mtq_target_defaults(mtq_replay_service)
target_link_libraries(mtq_replay_service PUBLIC mtq_replay mtq_dds)

add_executable(mtq-replay main.cc)
mtq_target_defaults(mtq-replay)
target_link_libraries(mtq-replay PRIVATE mtq_replay_service)
