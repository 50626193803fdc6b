# The transition publisher, in-process against an in-memory channel.
mtq_add_test(acting_test SOURCES transition_publisher_test.cc LIBS mtq_acting TIMEOUT 30)
