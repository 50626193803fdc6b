add_library(mtq_replay STATIC replay.cc)
add_library(mtq::replay ALIAS mtq_replay)
target_link_libraries(mtq_replay PUBLIC mtq_rl mtq_core)  # allowed: libraries
add_executable(mtq-replay main.cc)
target_link_libraries(mtq-replay PRIVATE mtq_replay)  # allowed: its own folder
