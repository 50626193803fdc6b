# The actor process: environments + policy -> mtq/transitions (the publisher
# is acting/'s); episode_counters: where the expert-mixing schedule stands,
# across restarts.
add_library(mtq_actor STATIC actor_service.cc episode_counters.cc)
mtq_target_defaults(mtq_actor)
target_link_libraries(mtq_actor PUBLIC mtq_tasks mtq_acting)

add_executable(mtq-actor main.cc)
mtq_target_defaults(mtq-actor)
target_link_libraries(mtq-actor PRIVATE mtq_actor)
