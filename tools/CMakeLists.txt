# Operator tools: heartbeat publisher, status listener, topic monitor.
add_library(mtq_tools STATIC status_monitor.cc)
mtq_target_defaults(mtq_tools)
target_link_libraries(mtq_tools PUBLIC mtq_dds)

add_executable(mtq-heartbeat heartbeat_main.cc)
mtq_target_defaults(mtq-heartbeat)
target_link_libraries(mtq-heartbeat PRIVATE mtq_dds)

add_executable(mtq-status status_main.cc)
mtq_target_defaults(mtq-status)
target_link_libraries(mtq-status PRIVATE mtq_tools)

add_executable(mtq-config config_main.cc)
mtq_target_defaults(mtq-config)
target_link_libraries(mtq-config PRIVATE mtq_core)

add_executable(mtq-control control_main.cc)
mtq_target_defaults(mtq-control)
target_link_libraries(mtq-control PRIVATE mtq_dds)

add_executable(mtq-eval eval_main.cc)
mtq_target_defaults(mtq-eval)
target_link_libraries(mtq-eval PRIVATE mtq_rl)

add_executable(mtq-prior prior_main.cc)
mtq_target_defaults(mtq-prior)
target_link_libraries(mtq-prior PRIVATE mtq_rl mtq_storage)

# The task suite on its own (scripted/random policies, novelty, speed).
add_executable(mtq-tasks tasks_main.cc)
mtq_target_defaults(mtq-tasks)
target_link_libraries(mtq-tasks PRIVATE mtq_tasks mtq_core)

add_executable(mtq-topic topic_main.cc)
mtq_target_defaults(mtq-topic)
target_link_libraries(mtq-topic PRIVATE mtq_dds)
