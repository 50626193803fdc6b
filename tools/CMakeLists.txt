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
