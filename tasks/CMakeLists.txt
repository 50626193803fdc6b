# tasks: the MuJoCo task suite (library mtq_tasks, namespace mtq::tasks).
# A task = one scene in tasks/assets + its code here (one .cc per scene: the
# open/close pairs share theirs) + one line in registry.cc.
# Depends on core only (configs); the CLI is tools/tasks_main.cc (mtq-tasks).
add_library(mtq_tasks STATIC
  task.cc
  registry.cc
  config.cc
  runner.cc
  demonstrations.cc
  pick_place.cc
  window.cc
  drawer.cc
  push.cc
  button_press_topdown.cc
  reach.cc
  door_open.cc
  peg_insert_side.cc
  novelty.cc
)
mtq_target_defaults(mtq_tasks)
target_link_libraries(mtq_tasks PUBLIC mujoco::mujoco mtq_proto)
