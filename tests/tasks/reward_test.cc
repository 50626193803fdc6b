#include "tasks/reward.h"

#include <gtest/gtest.h>

namespace mtq::tasks::reward {
namespace {

TEST(Tolerance, OneInsideBounds) {
  EXPECT_EQ(Tolerance(0.0, 0, 0.05, 0.1), 1.0);
  EXPECT_EQ(Tolerance(0.05, 0, 0.05, 0.1, Sigmoid::kGaussian), 1.0);
  EXPECT_EQ(Tolerance(0.03, 0.015, 0.05, 0.1), 1.0);
}

TEST(Tolerance, ValueAtMarginIsPointOne) {
  EXPECT_NEAR(Tolerance(0.15, 0, 0.05, 0.1), 0.1, 1e-12);
  EXPECT_NEAR(Tolerance(0.15, 0, 0.05, 0.1, Sigmoid::kGaussian), 0.1, 1e-12);
  // below the lower bound too
  EXPECT_NEAR(Tolerance(0.0, 0.015, 0.05, 0.015), 0.1, 1e-12);
}

TEST(Tolerance, LongTailAndGaussianShapes) {
  // long_tail: 1 / (1 + 9 d^2); gaussian: 0.1^(d^2)
  EXPECT_NEAR(Tolerance(0.1, 0, 0.05, 0.1), 1.0 / (1.0 + 9 * 0.25), 1e-12);
  EXPECT_NEAR(Tolerance(0.1, 0, 0.05, 0.1, Sigmoid::kGaussian), std::pow(0.1, 0.25), 1e-12);
  EXPECT_NEAR(Tolerance(2.05, 0, 0.05, 1.0), 1.0 / (1.0 + 9 * 4), 1e-12);
  // long tail decays slower than the gaussian far out
  EXPECT_GT(Tolerance(1.0, 0, 0.05, 0.1), Tolerance(1.0, 0, 0.05, 0.1, Sigmoid::kGaussian));
}

TEST(Tolerance, ZeroMarginIsAStep) {
  EXPECT_EQ(Tolerance(0.06, 0, 0.05, 0), 0.0);
  EXPECT_EQ(Tolerance(0.04, 0, 0.05, 0), 1.0);
  EXPECT_EQ(Tolerance(0.06, 0, 0.05, -1), 0.0);
}

TEST(Tolerance, InUnitInterval) {
  for (double x = -1; x <= 1; x += 0.01) {
    for (double m : {0.001, 0.1, 1.0}) {
      for (auto s : {Sigmoid::kGaussian, Sigmoid::kLongTail}) {
        const double v = Tolerance(x, 0, 0.05, m, s);
        EXPECT_GE(v, 0);
        EXPECT_LE(v, 1);
      }
    }
  }
}

TEST(Hamacher, Values) {
  EXPECT_EQ(Hamacher(0, 0), 0.0);
  EXPECT_EQ(Hamacher(1, 1), 1.0);
  EXPECT_EQ(Hamacher(1, 0.3), 0.3);
  EXPECT_EQ(Hamacher(0, 0.7), 0.0);
  EXPECT_NEAR(Hamacher(0.5, 0.5), 0.25 / 0.75, 1e-12);
  EXPECT_NEAR(Hamacher(0.2, 0.9), Hamacher(0.9, 0.2), 1e-15);
}

}  // namespace
}  // namespace mtq::tasks::reward
