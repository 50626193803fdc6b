cmake_minimum_required(VERSION 3.18)
project(mtqwale VERSION 0.1 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MTQ_WERROR "Treat warnings as errors (on in CI)" OFF)
option(MTQ_NATIVE "Compile for the build machine's CPU (-march=native)" ON)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

# Flags for our own code only (generated code is compiled without -Werror).
set(MTQ_WARNINGS -Wall -Wextra)
if(MTQ_WERROR)
  list(APPEND MTQ_WARNINGS -Werror)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
# No fused multiply-add contraction: with it, GCC computes the scalar peel of a
# vectorised loop with FMA and the vector body without (or the reverse), so a
# result depended on the heap alignment of its inputs and a lockstep life with
# one seed differed between runs in the last bits.
add_compile_options(-ffp-contract=off)
if(MTQ_NATIVE)
  add_compile_options(-march=native)
endif()

find_package(Threads REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(mujoco REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
find_package(spdlog REQUIRED)
find_package(GTest REQUIRED)
find_package(ZLIB REQUIRED)
find_package(OpenSSL REQUIRED)  # DDS Security: the files checked before Fast DDS loads them

# Where binaries find the repository's assets (MJCF scenes, DDS profiles)
# when MTQ_ROOT is not set in the environment.
add_compile_definitions(MTQ_SOURCE_ROOT="${CMAKE_SOURCE_DIR}")

# mtq_add_library(name SOURCES... DEPS...): our libraries with our warnings.
function(mtq_target_defaults target)
  target_compile_options(${target} PRIVATE ${MTQ_WARNINGS})
  target_include_directories(${target} PUBLIC ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
endfunction()

# The layer rule, at every build: a sideways or upward include fails it; and at
# the end of this file, the targets' link dependencies (mtq_check_layer_links).
include(cmake/check_layers.cmake)
add_custom_target(check_layers ALL
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_SOURCE_DIR} -P ${CMAKE_SOURCE_DIR}/cmake/check_layers.cmake
  COMMENT "check_layers: services include libraries only"
  VERBATIM)

enable_testing()

add_subdirectory(idl)
# Libraries, lowest layer first: core < tasks < rl, storage < acting. Services include
# libraries only, never each other (checked at every build: check_layers).
add_subdirectory(core)
add_subdirectory(tasks)
add_subdirectory(rl)
add_subdirectory(storage)
add_subdirectory(acting)
# Services (one process each) and operator tools.
add_subdirectory(actor)
add_subdirectory(learner)
add_subdirectory(replay_server)
add_subdirectory(discriminator_service)
add_subdirectory(single_life)
add_subdirectory(tools)
add_subdirectory(bench)
add_subdirectory(tests)
# Every target exists now: their links against the layer rule (a library or
# service linking a service, or a lower library an upper one, fails the configure).
mtq_check_layer_links()

# `programs`: every mtq-* executable the launcher runs, without the tests and
# benchmarks: what `launch/setup.sh` builds for the demo (`--tests`: all).
function(mtq_collect_programs dir out)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  foreach(t IN LISTS targets)
    get_target_property(type ${t} TYPE)
    if(type STREQUAL "EXECUTABLE" AND t MATCHES "^mtq-")
      list(APPEND found ${t})
    endif()
  endforeach()
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(sub IN LISTS subdirs)
    mtq_collect_programs(${sub} sub_found)
    list(APPEND found ${sub_found})
  endforeach()
  set(${out} ${found} PARENT_SCOPE)
endfunction()
set(mtq_programs "")
foreach(dir core tasks rl storage acting actor learner replay_server discriminator_service
        single_life tools)
  mtq_collect_programs(${CMAKE_SOURCE_DIR}/${dir} found)
  list(APPEND mtq_programs ${found})
endforeach()
add_custom_target(programs)
add_dependencies(programs check_layers ${mtq_programs})
