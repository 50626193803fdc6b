# Tests mirror the source folders: tests/<module>/ holds the GoogleTest suites
# of that module, each registered through mtq_add_test.
include(GoogleTest)

# mtq_add_test(<name> SOURCES a.cc b.cc LIBS lib1 lib2 [TIMEOUT s] [PROPERTIES k v ...])
function(mtq_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;PROPERTIES" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  add_executable(${name} ${T_SOURCES})
  mtq_target_defaults(${name})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  # Tests find the binaries under test through MTQ_BIN_DIR (or $MTQ_BIN).
  target_compile_definitions(${name} PRIVATE MTQ_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${T_TIMEOUT} ${T_PROPERTIES})
endfunction()

foreach(sub layers core tasks rl storage acting actor replay learner discriminator_service pipeline
            single_life resilience security network deploy)
  add_subdirectory(${sub})
endforeach()
