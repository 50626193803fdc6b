# Hosts on real network stacks: network namespaces made by
# hosts.sh, one launcher per host. Needs root; skipped otherwise.
# RUN_SERIAL: six hosts' clusters beside the other cluster tests overloaded two cores.
mtq_add_test(hosts_test SOURCES hosts_test.cc LIBS mtq_tools TIMEOUT 300 PROPERTIES RUN_SERIAL TRUE)
target_compile_definitions(hosts_test PRIVATE MTQ_REPO_ROOT="${CMAKE_SOURCE_DIR}")
add_dependencies(hosts_test mtq-actor mtq-replay mtq-learner mtq-status mtq-config)
