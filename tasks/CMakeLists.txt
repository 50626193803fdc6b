# tasks: the MuJoCo task suite (library mtq_tasks, namespace mtq::tasks).
# A task = one scene in tasks/assets + one .cc here + one line in registry.cc.
# Depends on core only (configs); the CLI is tools/tasks_main.cc (mtq-tasks).
add_library(mtq_tasks STATIC
  task.cc
  registry.cc
  config.cc
  runner.cc
  pick_place.cc
  window_open.cc
  window_close.cc
  drawer_open.cc
  drawer_close.cc
  push.cc
  button_press_topdown.cc
  reach.cc
)
mtq_target_defaults(mtq_tasks)
target_link_libraries(mtq_tasks PUBLIC mujoco::mujoco mtq_proto)
