# DDS Security: the launcher's security folder and real processes
# that authenticate, are refused, or refuse to start.
mtq_add_test(security_test SOURCES security_test.cc LIBS mtq_tools TIMEOUT 420)
target_compile_definitions(security_test PRIVATE MTQ_REPO_ROOT="${CMAKE_SOURCE_DIR}")
add_dependencies(security_test mtq-actor mtq-replay mtq-learner mtq-discriminator mtq-heartbeat
                 mtq-status mtq-topic mtq-config)
