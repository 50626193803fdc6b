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
