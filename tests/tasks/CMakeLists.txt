# Task suite tests: reward helpers, task mechanics, scripted experts.
mtq_add_test(tasks_test
  SOURCES reward_test.cc task_test.cc expert_test.cc reward_parity_test.cc demonstrations_test.cc
          novelty_test.cc door_peg_test.cc
  LIBS mtq_tasks
  TIMEOUT 300)
