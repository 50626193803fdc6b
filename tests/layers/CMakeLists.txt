# The layer rule (cmake/check_layers.cmake): the real tree passes (its includes
# here and at every build; its targets' links at every configure, the end of
# the top-level CMakeLists.txt), and for each rule a fixture fails naming
# every file or target that breaks it, and only those.
set(MTQ_LAYERS_SCRIPT ${CMAKE_SOURCE_DIR}/cmake/check_layers.cmake)
set(MTQ_LAYERS_DATA ${CMAKE_CURRENT_SOURCE_DIR}/testdata)
add_test(NAME layers_check
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_SOURCE_DIR} -P ${MTQ_LAYERS_SCRIPT})

# A sideways and an upward include, written from the root.
add_test(NAME layers_check_rejects_violations
  COMMAND ${CMAKE_COMMAND} -DROOT=${MTQ_LAYERS_DATA}/violating_tree -P ${MTQ_LAYERS_SCRIPT})
set_tests_properties(layers_check_rejects_violations PROPERTIES
  PASS_REGULAR_EXPRESSION "rl/upwards.h includes \"replay_server/replay_store.h\".*actor/sideways.h includes \"learner/learner_service.h\".*check_layers: 2 include\\(s\\)")

# "../learner/x.h": resolved against the including file's folder (relative
# includes that stay in a layer or go down pass).
add_test(NAME layers_check_rejects_relative_includes
  COMMAND ${CMAKE_COMMAND} -DROOT=${MTQ_LAYERS_DATA}/relative_include -P ${MTQ_LAYERS_SCRIPT})
set_tests_properties(layers_check_rejects_relative_includes PROPERTIES
  PASS_REGULAR_EXPRESSION "actor/relative.h includes \"\\.\\./learner/learner_service.h\" \\(= learner/learner_service.h;.*check_layers: 1 include\\(s\\)")
# <replay_server/x.h>: angle brackets that name a project folder.
add_test(NAME layers_check_rejects_angle_includes
  COMMAND ${CMAKE_COMMAND} -DROOT=${MTQ_LAYERS_DATA}/angle_include -P ${MTQ_LAYERS_SCRIPT})
set_tests_properties(layers_check_rejects_angle_includes PROPERTIES
  PASS_REGULAR_EXPRESSION "core/lowest.cc includes <single_life/life.h>.*core/lowest.cc includes <tests/common/cluster.h>.*rl/angle.h includes <replay_server/replay_store.h>.*check_layers: 3 include\\(s\\)")

# Targets: a configure of a fixture project whose targets link across the layers.
add_test(NAME layers_check_rejects_link_violations
  COMMAND ${CMAKE_COMMAND} -S ${MTQ_LAYERS_DATA}/violating_links
          -B ${CMAKE_CURRENT_BINARY_DIR}/violating_links
          -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER} -DMTQ_CHECK_LAYERS=${MTQ_LAYERS_SCRIPT})
set_tests_properties(layers_check_rejects_link_violations PROPERTIES TIMEOUT 120
  PASS_REGULAR_EXPRESSION "target mtq_wire \\(idl/\\) links mtq_core \\(core/\\).*target mtq_core_iface \\(core/\\) links mtq_learner \\(learner/\\).*target mtq_rl \\(rl/\\) links mtq_replay \\(replay_server/\\).*target mtq_rl \\(rl/\\) links mtq_learner \\(learner/\\).*target mtq-learner \\(learner/\\) links mtq::replay \\(= mtq_replay\\) \\(replay_server/\\).*check_layers: 5 link\\(s\\)")
