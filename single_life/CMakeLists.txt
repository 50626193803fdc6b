# single_life: the in-process, lockstep runner of MT-QWALE and its baselines
# (one process per life runs actor, learner and discriminator logic in turn,
# so the same seed gives the same life), the per-life cluster configs of the
# distributed mode, and that mode's acting process (mtq-life-actor). The
# result row is storage/life_result.h.
add_library(mtq_single_life STATIC life.cc distributed.cc life_actor.cc protocol.cc)
mtq_target_defaults(mtq_single_life)
target_link_libraries(mtq_single_life PUBLIC mtq_tasks mtq_rl mtq_storage mtq_acting mtq_core)

add_executable(mtq-single-life single_life_main.cc)
mtq_target_defaults(mtq-single-life)
target_link_libraries(mtq-single-life PRIVATE mtq_single_life)

add_executable(mtq-life-actor life_actor_main.cc)
mtq_target_defaults(mtq-life-actor)
target_link_libraries(mtq-life-actor PRIVATE mtq_single_life)
