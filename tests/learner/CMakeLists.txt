# The learner service's pure parts: the demo-share schedule.
mtq_add_test(learner_test SOURCES demo_share_test.cc LIBS mtq_learner TIMEOUT 60)
