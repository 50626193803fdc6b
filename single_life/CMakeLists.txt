# single_life: the single-life result row (mtq_life_result, shared with the
# actor's distributed single-life mode) and the in-process, lockstep runner of
# MT-QWALE and its baselines (issue 7): one process per life runs actor,
# learner and discriminator logic in turn, so the same seed gives the same life.
add_library(mtq_life_result STATIC result.cc)
mtq_target_defaults(mtq_life_result)
target_link_libraries(mtq_life_result PUBLIC mtq_tasks mtq_core)

add_library(mtq_single_life STATIC life.cc distributed.cc)
mtq_target_defaults(mtq_single_life)
target_link_libraries(mtq_single_life PUBLIC mtq_life_result mtq_tasks mtq_sac mtq_qwale mtq_replay mtq_learner mtq_core)

add_executable(mtq-single-life single_life_main.cc)
mtq_target_defaults(mtq-single-life)
target_link_libraries(mtq-single-life PRIVATE mtq_single_life)
