# End-to-end tests with the real processes on loopback, through the launcher.
mtq_add_test(pipeline_test SOURCES pipeline_test.cc LIBS mtq_core mtq_tools TIMEOUT 240)
target_compile_definitions(pipeline_test PRIVATE MTQ_REPO_ROOT="${CMAKE_SOURCE_DIR}")
# Needs every binary the launcher starts.
add_dependencies(pipeline_test mtq-actor mtq-replay mtq-learner mtq-discriminator mtq-status mtq-config)

# The dashboard in tmux against a real cluster (skipped where tmux is missing).
mtq_add_test(monitor_test SOURCES monitor_test.cc LIBS mtq_core mtq_tools TIMEOUT 180)
target_compile_definitions(monitor_test PRIVATE MTQ_REPO_ROOT="${CMAKE_SOURCE_DIR}")
add_dependencies(monitor_test mtq-actor mtq-replay mtq-learner mtq-discriminator mtq-status mtq-config)
