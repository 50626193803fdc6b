# discriminator_service: QWALE discriminator + reward math (mtq_qwale); the
# service targets go below it.
add_library(mtq_qwale STATIC
  qwale.cc
)
mtq_target_defaults(mtq_qwale)
# GCC 12 false positives inside Eigen's AVX-512 intrinsics.
target_compile_options(mtq_qwale PRIVATE -Wno-maybe-uninitialized)
target_link_libraries(mtq_qwale PUBLIC mtq_nn mtq_proto Eigen3::Eigen)
set_target_properties(mtq_qwale PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The DDS service and the process.
add_library(mtq_discriminator STATIC discriminator_service.cc)
mtq_target_defaults(mtq_discriminator)
target_link_libraries(mtq_discriminator PUBLIC mtq_qwale mtq_sac mtq_learner mtq_replay mtq_dds)

add_executable(mtq-discriminator main.cc)
mtq_target_defaults(mtq-discriminator)
target_link_libraries(mtq-discriminator PRIVATE mtq_discriminator)
