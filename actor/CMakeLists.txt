# actor/tasks: the MuJoCo task suite (library mtq_tasks, CLI mtq-tasks).
add_subdirectory(tasks)
