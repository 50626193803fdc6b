# acting: what every acting loop shares, the training actor's (actor/) and a
# single life's (single_life/): the newest policy from mtq/policy, and the
# transition publisher (batching, durable log, resend, flow control, drain),
# and what an acting process reads (ActingInputs: policy and stop commands).
add_library(mtq_acting STATIC acting_inputs.cc policy_slot.cc transition_publisher.cc)
mtq_target_defaults(mtq_acting)
target_link_libraries(mtq_acting PUBLIC mtq_rl mtq_storage mtq_dds)
