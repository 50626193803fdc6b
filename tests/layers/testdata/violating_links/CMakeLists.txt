# A project whose targets link across the layers: configuring it must fail in
# mtq_check_layer_links (cmake/check_layers.cmake), naming each of the five
# links marked "rejected" below and none of those marked "allowed".
#   cmake -S tests/layers/testdata/violating_links -B /tmp/x -DMTQ_CHECK_LAYERS=cmake/check_layers.cmake
cmake_minimum_required(VERSION 3.18)
project(violating_links LANGUAGES CXX)
include(${MTQ_CHECK_LAYERS})
foreach(sub idl core rl replay_server learner tests)
  add_subdirectory(${sub})
endforeach()
# rejected: a library linked to a service from another directory (CMake marks
# such a link with "::@(directory)")
target_link_libraries(mtq_rl PRIVATE mtq_learner)
mtq_check_layer_links()
