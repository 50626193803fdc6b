#include "replay_server/selector.h"

#include <vector>

#include <gtest/gtest.h>

namespace mtq::replay {
namespace {

TEST(UniformSelectorTest, SameSeedSameSequence) {
  UniformSelector a(42), b(42), c(43);
  std::vector<int64_t> sa, sb, sc;
  for (int i = 0; i < 100; ++i) {
    sa.push_back(a.Select(1000));
    sb.push_back(b.Select(1000));
    sc.push_back(c.Select(1000));
  }
  EXPECT_EQ(sa, sb);
  EXPECT_NE(sa, sc);
}

TEST(UniformSelectorTest, InRangeAndRoughlyUniform) {
  UniformSelector s(7);
  std::vector<int> counts(10, 0);
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const int64_t j = s.Select(10);
    ASSERT_GE(j, 0);
    ASSERT_LT(j, 10);
    ++counts[static_cast<size_t>(j)];
  }
  for (int c : counts) EXPECT_NEAR(c, n / 10, n / 100);  // within 10% of expectation
  EXPECT_EQ(s.Select(1), 0);
}

}  // namespace
}  // namespace mtq::replay
