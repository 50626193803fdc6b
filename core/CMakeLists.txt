# core: config, command line, logging, process frame, DDS helpers, CRC, JSON:
# what every process shares.
add_library(mtq_core STATIC
  config.cc
  cli.cc
  logging.cc
  process.cc
  crc32.cc
  atomic_file.cc
  drop_tally.cc
  text_proto.cc
  run_path.cc
)
mtq_target_defaults(mtq_core)
target_link_libraries(mtq_core PUBLIC mtq_proto spdlog::spdlog ZLIB::ZLIB Threads::Threads)

# DDS helpers (participant from XML profiles, typed readers/writers, status).
add_library(mtq_dds STATIC dds.cc dds_discovery.cc dds_identity.cc dds_security.cc wire_codec.cc
                           sample_client.cc)
mtq_target_defaults(mtq_dds)
target_link_libraries(mtq_dds PUBLIC mtq_core mtq_wire fastrtps fastcdr PRIVATE OpenSSL::Crypto)

add_subdirectory(nn)
