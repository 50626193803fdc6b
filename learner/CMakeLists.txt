# learner: MT-SAC library (mtq_sac); the learner service targets go below it.
add_library(mtq_sac STATIC
  sac.cc
  sac_embedding.cc
)
mtq_target_defaults(mtq_sac)
# GCC 12 false positives inside Eigen's AVX-512 intrinsics.
target_compile_options(mtq_sac PRIVATE -Wno-maybe-uninitialized)
target_link_libraries(mtq_sac PUBLIC mtq_nn mtq_proto Eigen3::Eigen)
set_target_properties(mtq_sac PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Checkpoints, the DDS service and the process.
add_library(mtq_learner STATIC checkpointer.cc learner_service.cc)
mtq_target_defaults(mtq_learner)
target_link_libraries(mtq_learner PUBLIC mtq_sac mtq_qwale mtq_dds)

add_executable(mtq-learner main.cc)
mtq_target_defaults(mtq-learner)
target_link_libraries(mtq-learner PRIVATE mtq_learner)
