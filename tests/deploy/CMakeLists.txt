# The container image and a cluster of containers. The image is
# built once by the container_image test (deploy/container/build.sh, skipped
# with code 77 where there is no podman), which the containers test needs.
add_test(NAME container_image COMMAND ${CMAKE_SOURCE_DIR}/deploy/container/build.sh --if-engine)
set_tests_properties(container_image PROPERTIES FIXTURES_SETUP container_image SKIP_RETURN_CODE 77
                     TIMEOUT 900 RUN_SERIAL TRUE)
mtq_add_test(containers_test SOURCES containers_test.cc LIBS mtq_tools TIMEOUT 300
             PROPERTIES FIXTURES_REQUIRED container_image RUN_SERIAL TRUE)
target_compile_definitions(containers_test PRIVATE MTQ_REPO_ROOT="${CMAKE_SOURCE_DIR}")
