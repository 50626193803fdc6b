# The learner service: its demo-share schedule, and the service driven
# in-process on batches from memory.
mtq_add_test(learner_test SOURCES demo_share_test.cc learner_service_test.cc LIBS mtq_learner
             TIMEOUT 120)
