# replay_server: the replay and prior-data server.
#   mtq_replay: the transport-free logic (tables, selector, rate limiter, WAL,
#   dataset files, ReplayStore), tested in tests/replay/.
# The DDS service and main.cc (mtq-replay) are appended below this library.

add_library(mtq_replay STATIC
  table.cc
  rate_limiter.cc
  wal.cc
  wal_record.cc
  dataset.cc
  replay_store.cc
)
mtq_target_defaults(mtq_replay)
target_link_libraries(mtq_replay PUBLIC mtq_proto spdlog::spdlog Threads::Threads)
# crc32 comes from core/; take it from mtq_core once that library builds it,
# until then compile the one file here.
get_target_property(_mtq_core_sources mtq_core SOURCES)
if(_mtq_core_sources MATCHES "crc32\\.cc")
  target_link_libraries(mtq_replay PUBLIC mtq_core)
else()
  target_sources(mtq_replay PRIVATE ${CMAKE_SOURCE_DIR}/core/crc32.cc)
endif()

# The DDS service and the process.
add_library(mtq_replay_service STATIC replay_service.cc)
mtq_target_defaults(mtq_replay_service)
target_link_libraries(mtq_replay_service PUBLIC mtq_replay mtq_dds)

add_executable(mtq-replay main.cc)
mtq_target_defaults(mtq-replay)
target_link_libraries(mtq-replay PRIVATE mtq_replay_service)
