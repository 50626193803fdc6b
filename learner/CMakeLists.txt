# learner: the MT-SAC learner service (MT-SAC itself and checkpoints are in rl/).
add_library(mtq_learner STATIC learner_service.cc)
mtq_target_defaults(mtq_learner)
target_link_libraries(mtq_learner PUBLIC mtq_rl mtq_dds)

add_executable(mtq-learner main.cc)
mtq_target_defaults(mtq-learner)
target_link_libraries(mtq-learner PRIVATE mtq_learner)
