add_library(mtq_learner STATIC learner.cc)
target_link_libraries(mtq_learner PUBLIC mtq_rl mtq_core_iface)  # allowed: libraries
add_executable(mtq-learner main.cc)
target_link_libraries(mtq-learner PRIVATE mtq_learner mtq::replay)  # rejected: mtq::replay
