# The discriminator service driven in-process on batches from memory.
mtq_add_test(discriminator_service_test SOURCES discriminator_service_test.cc
             LIBS mtq_discriminator TIMEOUT 120)
