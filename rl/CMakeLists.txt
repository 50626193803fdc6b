# rl: the learning math (library mtq_rl, namespace mtq::rl): MT-SAC and its
# task embeddings, the QWALE discriminator and rewards, learner checkpoints,
# and policy evaluation on the task suite. Depends on core and tasks.
add_library(mtq_rl STATIC
  sac.cc
  sac_embedding.cc
  qwale.cc
  checkpointer.cc
  policy_eval.cc
)
mtq_target_defaults(mtq_rl)
# GCC 12 false positives inside Eigen's AVX-512 intrinsics.
target_compile_options(mtq_rl PRIVATE -Wno-maybe-uninitialized)
target_link_libraries(mtq_rl PUBLIC mtq_nn mtq_tasks mtq_core mtq_proto Eigen3::Eigen)
set_target_properties(mtq_rl PROPERTIES POSITION_INDEPENDENT_CODE ON)
