# The actor process: environments + policy -> mtq/transitions.
# transition_publisher: batching, durable log, resend, flow control, drain;
# episode_counters: where the expert-mixing schedule stands, across restarts.
add_library(mtq_actor STATIC actor_service.cc transition_publisher.cc episode_counters.cc)
mtq_target_defaults(mtq_actor)
target_link_libraries(mtq_actor PUBLIC mtq_tasks mtq_rl mtq_storage mtq_dds)

add_executable(mtq-actor main.cc)
mtq_target_defaults(mtq-actor)
target_link_libraries(mtq-actor PRIVATE mtq_actor)
