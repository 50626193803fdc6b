# actor/tasks: the MuJoCo task suite (library mtq_tasks, CLI mtq-tasks).
add_subdirectory(tasks)

# The actor process: environments + policy -> mtq/transitions.
# batch_log: the actor's own write-ahead log (replay_server's Wal);
# episode_counters: where the expert-mixing schedule stands, across restarts.
add_library(mtq_actor STATIC actor_service.cc batch_log.cc episode_counters.cc)
mtq_target_defaults(mtq_actor)
target_link_libraries(mtq_actor PUBLIC mtq_tasks mtq_sac mtq_life_result mtq_dds mtq_replay)

add_executable(mtq-actor main.cc)
mtq_target_defaults(mtq-actor)
target_link_libraries(mtq-actor PRIVATE mtq_actor)
