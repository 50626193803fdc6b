#include "replay_server/rate_limiter.h"

#include <atomic>
#include <thread>

#include <gtest/gtest.h>

namespace mtq::replay {
namespace {

using std::chrono::milliseconds;

TEST(RateLimiterTest, WindowFromSamplesPerInsertAndErrorBuffer) {
  RateLimiter r(4, 10, 8);
  EXPECT_DOUBLE_EQ(r.min_diff(), 4 * 10 - 8);
  EXPECT_DOUBLE_EQ(r.max_diff(), 4 * 10 + 8);
}

TEST(RateLimiterTest, NoSampleBeforeMinSize) {
  RateLimiter r(1, 5, 100);
  r.Insert(4);
  EXPECT_FALSE(r.CanSample(1));
  r.Insert(1);
  EXPECT_TRUE(r.CanSample(1));
  // evictions lower the size below the gate again
  r.Delete(1);
  EXPECT_FALSE(r.CanSample(1));
}

TEST(RateLimiterTest, KeepsSamplesPerInsertRatio) {
  // spi 2, min size 1, buffer 4: diff = 2*inserts - samples in [2-4, 2+4] = [-2, 6]
  RateLimiter r(2, 1, 4);
  EXPECT_TRUE(r.CanInsert(1));   // within min size: always
  r.Insert(1);                   // diff 2
  EXPECT_TRUE(r.CanInsert(1));   // would be 4
  EXPECT_TRUE(r.CanInsert(2));   // would be 6
  EXPECT_FALSE(r.CanInsert(3));  // would be 8 > 6
  EXPECT_TRUE(r.CanSample(4));   // 2 - 4 = -2 >= -2
  EXPECT_FALSE(r.CanSample(5));
  r.Sample(4);  // diff -2
  EXPECT_FALSE(r.CanSample(1));
  r.Insert(1);  // diff 0
  EXPECT_TRUE(r.CanSample(2));
  EXPECT_FALSE(r.CanSample(3));
}

TEST(RateLimiterTest, ZeroSamplesPerInsertOnlyGatesMinSize) {
  RateLimiter r(0, 3, 0);
  r.Insert(2);
  EXPECT_FALSE(r.CanSample(1));
  r.Insert(1);
  EXPECT_TRUE(r.CanSample(1000000));
  EXPECT_TRUE(r.CanInsert(1000000));
}

TEST(RateLimiterTest, RejectsWindowThatCanDeadlock) {
  EXPECT_THROW(RateLimiter(8, 1, 4), std::invalid_argument);
  EXPECT_THROW(RateLimiter(-1, 1, 4), std::invalid_argument);
  EXPECT_THROW(RateLimiter(1, 0, 4), std::invalid_argument);
  EXPECT_NO_THROW(RateLimiter(8, 1, 8));
}

TEST(RateLimiterTest, AwaitTimesOut) {
  RateLimiter r(1, 1, 2);
  EXPECT_EQ(r.AwaitAndRecordSample(1, milliseconds(20)), RateLimiter::Wait::kTimeout);
  EXPECT_EQ(r.state().samples, 0);
}

TEST(RateLimiterTest, AwaitSampleWakesOnInsert) {
  RateLimiter r(1, 2, 10);
  std::thread t([&] {
    std::this_thread::sleep_for(milliseconds(20));
    r.Insert(2);
  });
  EXPECT_EQ(r.AwaitAndRecordSample(1, milliseconds(5000)), RateLimiter::Wait::kOk);
  EXPECT_EQ(r.state().samples, 1);
  t.join();
}

TEST(RateLimiterTest, AwaitInsertWakesOnSample) {
  RateLimiter r(1, 1, 1);  // window [0, 2]
  r.Insert(3);             // diff 3 (the first insert went through the min-size gate)
  std::thread t([&] {
    std::this_thread::sleep_for(milliseconds(20));
    r.Sample(2);  // diff 1
  });
  EXPECT_EQ(r.AwaitAndRecordInsert(1, milliseconds(5000)), RateLimiter::Wait::kOk);
  EXPECT_EQ(r.state().inserts, 4);
  t.join();
}

TEST(RateLimiterTest, CancelWakesAllWaiters) {
  RateLimiter r(1, 100, 10);
  std::atomic<int> cancelled{0};
  std::vector<std::thread> ts;
  for (int i = 0; i < 4; ++i) {
    ts.emplace_back([&] {
      if (r.AwaitAndRecordSample(1, milliseconds(10000)) == RateLimiter::Wait::kCancelled) {
        ++cancelled;
      }
    });
  }
  std::this_thread::sleep_for(milliseconds(20));
  r.Cancel();
  for (auto& t : ts) t.join();
  EXPECT_EQ(cancelled, 4);
  EXPECT_EQ(r.AwaitCanInsert(1, milliseconds(10)), RateLimiter::Wait::kCancelled);
}

TEST(RateLimiterTest, ConcurrentProducersConsumersHoldTheRatio) {
  const double spi = 4;
  RateLimiter r(spi, 10, 16);
  std::atomic<bool> stop{false};
  std::thread producer([&] {
    for (int i = 0; i < 2000 && !stop; ++i) {
      if (r.AwaitAndRecordInsert(1, milliseconds(2000)) != RateLimiter::Wait::kOk) break;
    }
  });
  std::thread consumer([&] {
    while (!stop) {
      if (r.AwaitAndRecordSample(2, milliseconds(200)) != RateLimiter::Wait::kOk) break;
      const auto s = r.state();
      const double diff = s.inserts * spi - s.samples;
      if (diff < r.min_diff() || diff > r.max_diff()) ADD_FAILURE() << diff;
    }
  });
  producer.join();
  stop = true;
  consumer.join();
  const auto s = r.state();
  EXPECT_EQ(s.inserts, 2000);
  EXPECT_NEAR(static_cast<double>(s.samples) / s.inserts, spi, 0.1);
}

}  // namespace
}  // namespace mtq::replay
