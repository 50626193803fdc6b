# The layer rule (cmake/check_layers.cmake): the real tree passes, and a tree
# with one sideways and one upward include fails naming both.
add_test(NAME layers_check
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_SOURCE_DIR} -P ${CMAKE_SOURCE_DIR}/cmake/check_layers.cmake)
add_test(NAME layers_check_rejects_violations
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/testdata/violating_tree
          -P ${CMAKE_SOURCE_DIR}/cmake/check_layers.cmake)
set_tests_properties(layers_check_rejects_violations PROPERTIES
  PASS_REGULAR_EXPRESSION "rl/upwards.h includes \"replay_server/replay_store.h\".*actor/sideways.h includes \"learner/learner_service.h\".*2 include")
