#include <gtest/gtest.h>

#include "learner/learner_service.h"

namespace mtq::learner {
namespace {

TEST(DemoShareTest, WarmStartThenLinearDecayThenFinal) {
  config::LearnerConfig lc;
  lc.set_bc_warmstart_updates(100);
  lc.set_demo_share(0.5f);
  lc.set_demo_share_final(0.25f);
  lc.set_demo_share_decay_updates(1000);
  EXPECT_EQ(DemoShare(lc, 0), 1.f) << "the warm start draws only demos";
  EXPECT_EQ(DemoShare(lc, 99), 1.f);
  EXPECT_FLOAT_EQ(DemoShare(lc, 100), 0.5f);
  EXPECT_FLOAT_EQ(DemoShare(lc, 600), 0.375f);
  EXPECT_FLOAT_EQ(DemoShare(lc, 1100), 0.25f);
  EXPECT_FLOAT_EQ(DemoShare(lc, 1000000), 0.25f);
}

TEST(DemoShareTest, DefaultsDrawNoDemosAndAFixedShareStaysFixed) {
  config::LearnerConfig lc;
  EXPECT_EQ(DemoShare(lc, 0), 0.f);
  EXPECT_EQ(DemoShare(lc, 12345), 0.f);
  lc.set_demo_share(0.5f);  // RLPD's symmetric sampling, no decay
  EXPECT_EQ(DemoShare(lc, 0), 0.5f);
  EXPECT_EQ(DemoShare(lc, 12345), 0.5f);
}

}  // namespace
}  // namespace mtq::learner
