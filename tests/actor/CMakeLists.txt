# The actor's own state on disk, in-process (the process itself runs in the
# cluster tests).
mtq_add_test(actor_test SOURCES episode_counters_test.cc LIBS mtq_actor TIMEOUT 30)
