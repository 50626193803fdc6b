#include "tasks/demonstrations.h"

#include <set>

#include <gtest/gtest.h>

namespace mtq::tasks {
namespace {

TEST(LayoutTest, MetaWorldLayoutsAreFreshDrawsInsideTheRanges) {
  TaskOptions o;
  o.layout = LayoutKind::kMetaWorld;
  for (const std::string& name : MtQwaleTasks()) {
    auto task = MakeTask(name, o);
    const Box& box = task->spec().object_range;
    std::set<double> xs;
    for (uint64_t seed = 0; seed < 20; ++seed) {
      const Layout l = task->SampleLayout(seed);
      for (int i = 0; i < 3; ++i) {
        EXPECT_GE(l.object[i], box.lo[i] - 1e-12) << name;
        EXPECT_LE(l.object[i], box.hi[i] + 1e-12) << name;
      }
      if (task->spec().free_goal) {
        for (int i = 0; i < 3; ++i) {
          EXPECT_GE(l.goal[i], task->spec().goal_range.lo[i] - 1e-12) << name;
          EXPECT_LE(l.goal[i], task->spec().goal_range.hi[i] + 1e-12) << name;
        }
      }
      xs.insert(l.object[0] + 10 * l.object[1]);
      EXPECT_EQ(task->SampleLayout(seed).object, l.object) << "deterministic per seed";
    }
    // window-close's range is a line in y; every other task moves in x too
    EXPECT_GT(xs.size(), 15u) << name << ": a new layout every seed";
  }
}

TEST(DemonstrationsTest, ExpertEpisodesSucceedAndAreConsistentTransitions) {
  TaskOptions o;
  o.layout = LayoutKind::kMetaWorld;
  o.max_episode_steps = 200;
  DemoOptions d;
  d.episodes = 3;
  d.action_noise = 0.1f;
  for (const char* name : {"push", "drawer-close"}) {
    Batch b;
    const DemoStats s = CollectDemonstrations(name, o, d, &b);
    EXPECT_EQ(s.episodes, 3);
    EXPECT_EQ(s.transitions, 3 * 200) << name;
    EXPECT_EQ(b.size, 600);
    EXPECT_GE(s.successes, 2) << name;
    for (int i = 0; i < b.size; ++i) {
      EXPECT_EQ(b.task[i], TaskId(name));
      EXPECT_EQ(b.terminal[i], 0);
      for (int j = 0; j < kActDim; ++j) {
        EXPECT_LE(std::abs(b.action[static_cast<size_t>(i) * kActDim + j]), 1.f);
      }
      // next_obs of step i is obs of step i + 1 within an episode
      if ((i + 1) % 200 != 0) {
        for (int k = 0; k < kObsDim; ++k) {
          ASSERT_EQ(b.next_obs[static_cast<size_t>(i) * kObsDim + k],
                    b.obs[static_cast<size_t>(i + 1) * kObsDim + k]);
        }
      }
    }
    Batch again;
    CollectDemonstrations(name, o, d, &again);
    EXPECT_EQ(again.action, b.action) << "the same seed records the same demos";
  }
}

}  // namespace
}  // namespace mtq::tasks
