# The transition publisher, in-process against an in-memory channel; the
# policy slot against hostile policy samples.
mtq_add_test(acting_test SOURCES transition_publisher_test.cc policy_slot_test.cc LIBS mtq_acting
             TIMEOUT 30)
