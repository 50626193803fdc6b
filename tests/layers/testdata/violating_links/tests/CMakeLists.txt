add_executable(everything_test test.cc)
# allowed: tests/ may link anything
target_link_libraries(everything_test PRIVATE mtq_wire mtq_core mtq_rl mtq_replay mtq_learner)
