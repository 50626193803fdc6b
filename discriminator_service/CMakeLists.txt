# discriminator_service: the QWALE discriminator service (its math is in rl/).
add_library(mtq_discriminator STATIC discriminator_service.cc)
mtq_target_defaults(mtq_discriminator)
target_link_libraries(mtq_discriminator PUBLIC mtq_rl mtq_storage mtq_dds)

add_executable(mtq-discriminator main.cc)
mtq_target_defaults(mtq-discriminator)
target_link_libraries(mtq-discriminator PRIVATE mtq_discriminator)
