// Task mechanics: registry, observation layout, control, masking,
// determinism, novelty sampling, bad input, instability, options.
#include "tasks/task.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

#include "idl/config.pb.h"

namespace mtq::tasks {
namespace {

class EachTask : public ::testing::TestWithParam<std::string> {};

std::string ParamName(const ::testing::TestParamInfo<std::string>& info) {
  std::string s = info.param;
  for (char& c : s) {
    if (c == '-') c = '_';
  }
  return s;
}

INSTANTIATE_TEST_SUITE_P(All, EachTask, ::testing::ValuesIn(TaskNames()), ParamName);

bool SameBits(const Observation& a, const Observation& b) {
  return std::memcmp(a.data(), b.data(), sizeof(a)) == 0;
}

TEST(Registry, IdsAndNames) {
  const std::vector<std::string> expected = {"pick-place",           "window-open",  "window-close",
                                             "drawer-open",          "drawer-close", "push",
                                             "button-press-topdown", "reach",        "door-open",
                                             "peg-insert-side"};
  ASSERT_EQ(TaskNames(), expected);
  for (int i = 0; i < static_cast<int>(expected.size()); ++i) {
    EXPECT_EQ(TaskId(expected[i]), i);
    auto t = MakeTask(expected[i]);
    EXPECT_EQ(t->id(), i);
    EXPECT_EQ(t->name(), expected[i]);
  }
  EXPECT_EQ(TaskId("door-close"), -1);
  ASSERT_EQ(MtQwaleTasks().size(), 7u);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(TaskId(MtQwaleTasks()[i]), i);
}

TEST(Registry, UnknownNameListsValidNames) {
  try {
    MakeTask("pick-plaice");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("pick-plaice"), std::string::npos) << what;
    for (const auto& n : TaskNames()) EXPECT_NE(what.find(n), std::string::npos) << what;
  }
  EXPECT_THROW(MakeScriptedPolicy("nope"), std::invalid_argument);
}

TEST_P(EachTask, ObservationLayout) {
  auto t = MakeTask(GetParam());
  static_assert(std::tuple_size<Observation>::value == 39);
  static_assert(std::tuple_size<Action>::value == 4);
  const Observation& o = t->observation();
  Info info = t->info();
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(o[i], static_cast<float>(info.tcp[i]));
    EXPECT_EQ(o[4 + i], static_cast<float>(info.object[i]));
    EXPECT_EQ(o[kGoalBegin + i], static_cast<float>(info.goal[i]));
  }
  EXPECT_NEAR(o[3], 1.0, 1e-3);  // gripper open after reset
  const double qn = o[7] * o[7] + o[8] * o[8] + o[9] * o[9] + o[10] * o[10];
  EXPECT_NEAR(qn, 1.0, 1e-5);        // unit quaternion, w first
  EXPECT_GT(std::abs(o[7]), 0.99f);  // objects start upright / unrotated
  for (int i = 11; i < 18; ++i) EXPECT_EQ(o[i], 0.0f) << i;
  // previous-frame slot = current frame on reset
  for (int i = 0; i < 18; ++i) EXPECT_EQ(o[18 + i], o[i]) << i;
  // hand initial position (TCP is 4.5 cm below the hand)
  EXPECT_NEAR(o[0], t->spec().hand_init[0], 0.01);
  EXPECT_NEAR(o[1], t->spec().hand_init[1], 0.01);
  EXPECT_NEAR(o[2], t->spec().hand_init[2] - 0.045, 0.01);

  // after a step the previous slot holds the last frame
  Observation before = o;
  t->Step({0.5f, 0.5f, 0.5f, 1.0f});
  for (int i = 0; i < 18; ++i) EXPECT_EQ(o[18 + i], before[i]) << i;
  for (int i = 0; i < 3; ++i) EXPECT_EQ(o[kGoalBegin + i], before[kGoalBegin + i]);
  EXPECT_GT(o[1], before[1]);  // moved along +y
}

TEST_P(EachTask, GoalMaskingZeroesExactly36To39) {
  TaskOptions masked_options;
  masked_options.mask_goal = true;
  auto visible = MakeTask(GetParam());
  auto masked = MakeTask(GetParam(), masked_options);
  RandomPolicy p(3);
  for (int step = 0; step < 20; ++step) {
    const Observation& a = visible->observation();
    const Observation& b = masked->observation();
    for (int i = 0; i < kGoalBegin; ++i) ASSERT_EQ(a[i], b[i]) << "step " << step << " i " << i;
    for (int i = kGoalBegin; i < kObsDim; ++i) ASSERT_EQ(b[i], 0.0f);
    EXPECT_NE(a[kGoalBegin] * a[kGoalBegin] + a[kGoalBegin + 1] * a[kGoalBegin + 1], 0.0f);
    EXPECT_EQ(masked->info().goal, visible->info().goal);  // info keeps the true goal
    const Action act = p.Act(a);
    const StepResult ra = visible->Step(act), rb = masked->Step(act);
    ASSERT_EQ(ra.reward, rb.reward);
  }
}

TEST_P(EachTask, ActionsAreClippedAndScaled) {
  auto big = MakeTask(GetParam());
  auto unit = MakeTask(GetParam());
  const int mocap = big->model()->body_mocapid[mj_name2id(big->model(), mjOBJ_BODY, "mocap")];
  const double y0 = big->data()->mocap_pos[3 * mocap + 1];
  big->Step({5.0f, 7.0f, -3.0f, 9.0f});
  unit->Step({1.0f, 1.0f, -1.0f, 1.0f});
  EXPECT_TRUE(SameBits(big->observation(), unit->observation()));
  EXPECT_NEAR(big->data()->mocap_pos[3 * mocap + 1] - y0, 0.01, 1e-12);  // 1/100 per unit
  EXPECT_EQ(big->data()->ctrl[0], 1.0);
  EXPECT_EQ(big->data()->ctrl[1], -1.0);
  // the mocap never leaves its box
  for (int i = 0; i < 80; ++i) big->Step({1, -1, 1, -1});
  const mjtNum* m = big->data()->mocap_pos + 3 * mocap;
  for (int i = 0; i < 3; ++i) {
    EXPECT_GE(m[i], kMocapLow[i]);
    EXPECT_LE(m[i], kMocapHigh[i]);
  }
  EXPECT_EQ(m[1], kMocapLow[1]);
  EXPECT_EQ(m[2], kMocapHigh[2]);
}

TEST_P(EachTask, RewardInRangeUnderRandomActions) {
  TaskOptions o;
  o.novelty_radius = 0.3f;
  auto t = MakeTask(GetParam(), o);
  RandomPolicy p(11);
  for (int ep = 0; ep < 2; ++ep) {
    t->Reset(ep);
    for (int i = 0; i < 150; ++i) {
      const StepResult r = t->Step(p.Act(t->observation()));
      ASSERT_TRUE(std::isfinite(r.reward));
      ASSERT_GE(r.reward, 0.0f);
      ASSERT_LE(r.reward, 10.0f);
      ASSERT_FALSE(r.unstable);
    }
  }
}

TEST_P(EachTask, SameSeedSameTrajectoryBitwise) {
  for (float radius : {0.0f, 0.3f}) {
    TaskOptions o;
    o.novelty_radius = radius;
    auto a = MakeTask(GetParam(), o);
    auto b = MakeTask(GetParam(), o);
    a->Reset(42);
    // b runs another episode first: nothing may leak across resets
    b->Reset(7);
    for (int i = 0; i < 10; ++i) b->Step({1, 1, -1, 1});
    b->Reset(42);
    RandomPolicy pa(5), pb(5);
    for (int i = 0; i < 60; ++i) {
      ASSERT_TRUE(SameBits(a->observation(), b->observation())) << "step " << i;
      const StepResult ra = a->Step(pa.Act(a->observation()));
      const StepResult rb = b->Step(pb.Act(b->observation()));
      ASSERT_EQ(std::memcmp(&ra.reward, &rb.reward, sizeof(float)), 0);
      ASSERT_EQ(ra.success, rb.success);
    }
  }
}

TEST_P(EachTask, TrainingLayoutIsFixedAndFromMetaWorldRanges) {
  auto t = MakeTask(GetParam());
  const Layout train = t->training_layout();
  const TaskSpec& s = t->spec();
  EXPECT_TRUE(s.object_range.Contains(train.object));
  if (s.free_goal) {
    for (int i = 0; i < 2; ++i) {
      EXPECT_GE(train.goal[i], s.goal_range.lo[i]);
      EXPECT_LE(train.goal[i], s.goal_range.hi[i]);
    }
    EXPECT_GE(std::hypot(train.goal[0] - train.object[0], train.goal[1] - train.object[1]),
              s.min_goal_dist_xy);
  }
  for (uint64_t seed : {0ull, 1ull, 12345ull}) {
    t->Reset(seed);
    EXPECT_EQ(t->layout().object, train.object);
    EXPECT_EQ(t->layout().goal, train.goal);
  }
  // another instance draws the same training layout
  auto u = MakeTask(GetParam());
  EXPECT_EQ(u->training_layout().object, train.object);
  EXPECT_EQ(u->training_layout().goal, train.goal);
}

TEST_P(EachTask, NoveltyWithinRadiusOnTableReproducible) {
  const float r = 0.3f;
  TaskOptions o;
  o.novelty_radius = r;
  auto t = MakeTask(GetParam(), o);
  const Layout train = t->training_layout();
  const TaskSpec& s = t->spec();
  int moved = 0;
  for (uint64_t seed = 0; seed < 300; ++seed) {
    const Layout l = t->SampleLayout(seed);
    const Layout again = t->SampleLayout(seed);
    ASSERT_EQ(l.object, again.object);
    ASSERT_EQ(l.goal, again.goal);
    const double dxy = std::hypot(l.object[0] - train.object[0], l.object[1] - train.object[1]);
    EXPECT_LE(dxy, r + 1e-9);
    EXPECT_EQ(l.object[2], train.object[2]);  // stays on the table plane
    EXPECT_GE(l.object[0], kTableXMin);
    EXPECT_LE(l.object[0], kTableXMax);
    EXPECT_GE(l.object[1], kTableYMin);
    EXPECT_LE(l.object[1], kTableYMax);
    EXPECT_TRUE(s.object_region.Contains(l.object));
    // reachable: inside the mocap box in x, y
    EXPECT_GE(l.object[0], kMocapLow[0]);
    EXPECT_LE(l.object[0], kMocapHigh[0]);
    EXPECT_GE(l.object[1], kMocapLow[1]);
    EXPECT_LE(l.object[1], kMocapHigh[1]);
    const double dg =
        std::sqrt(std::pow(l.goal[0] - train.goal[0], 2) + std::pow(l.goal[1] - train.goal[1], 2) +
                  std::pow(l.goal[2] - train.goal[2], 2));
    EXPECT_LE(dg, r + 1e-9);
    if (s.free_goal) {
      EXPECT_TRUE(s.goal_region.Contains(l.goal));
    }
    if (dxy > 0.05) ++moved;
  }
  EXPECT_GT(moved, 200);  // it does move things
  // Reset uses the sample, and the object really is there
  t->Reset(17);
  const Layout l = t->SampleLayout(17);
  EXPECT_EQ(t->layout().object, l.object);
  EXPECT_EQ(t->info().goal, l.goal);
  if (s.object_site.empty()) {
    EXPECT_NEAR(t->info().object[0], l.object[0], 0.005);
    EXPECT_NEAR(t->info().object[1], l.object[1], 0.005);
  }
  EXPECT_NE(t->SampleLayout(1).object, t->SampleLayout(2).object);
}

TEST_P(EachTask, NonFiniteActionIsRejectedBeforePhysics) {
  auto t = MakeTask(GetParam());
  const double time = t->data()->time;
  const Observation before = t->observation();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (int i = 0; i < 4; ++i) {
    Action a = {0, 0, 0, 0};
    a[i] = nan;
    try {
      t->Step(a);
      FAIL() << "no exception";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("NaN"), std::string::npos) << e.what();
    }
    a[i] = -inf;
    EXPECT_THROW(t->Step(a), std::invalid_argument);
  }
  EXPECT_EQ(t->data()->time, time);
  EXPECT_EQ(t->steps(), 0);
  EXPECT_TRUE(SameBits(before, t->observation()));
  EXPECT_FALSE(std::isnan(t->data()->mocap_pos[0]));
}

TEST_P(EachTask, InstabilityEndsTheEpisodeAndIsReported) {
  auto t = MakeTask(GetParam());
  t->Step({0, 0, 0, 0});
  const Observation last = t->observation();
  t->data()->qvel[0] = std::numeric_limits<double>::quiet_NaN();  // simulate a blow-up
  const StepResult r = t->Step({0, 0, 0, 0});
  EXPECT_TRUE(r.unstable);
  EXPECT_TRUE(r.truncated);
  EXPECT_EQ(r.reward, 0.0f);
  const Info info = t->info();
  EXPECT_TRUE(info.unstable);
  EXPECT_FALSE(info.warning.empty());
  EXPECT_TRUE(SameBits(last, t->observation()));  // the last valid observation is kept
  EXPECT_THROW(t->Step({0, 0, 0, 0}), std::logic_error);
  t->Reset(0);
  EXPECT_FALSE(t->info().unstable);
  EXPECT_FALSE(t->Step({0, 0, 0, 0}).unstable);
}

TEST(Task, TruncatesAtMaxEpisodeSteps) {
  TaskOptions o;
  o.max_episode_steps = 5;
  auto t = MakeTask("reach", o);
  for (int i = 1; i <= 5; ++i) EXPECT_EQ(t->Step({0, 0, 0, 0}).truncated, i == 5);
  EXPECT_TRUE(t->info().truncated);
  EXPECT_THROW(t->Step({0, 0, 0, 0}), std::logic_error);
  t->Reset(1);
  EXPECT_EQ(t->steps(), 0);
  EXPECT_FALSE(t->Step({0, 0, 0, 0}).truncated);
}

TEST(Task, RejectsInvalidOptions) {
  TaskOptions o;
  o.novelty_radius = -1;
  EXPECT_THROW(MakeTask("push", o), std::invalid_argument);
  o = {};
  o.max_episode_steps = 0;
  EXPECT_THROW(MakeTask("push", o), std::invalid_argument);
  o = {};
  o.mass_scale = 0;
  EXPECT_THROW(MakeTask("push", o), std::invalid_argument);
  o = {};
  o.wind[1] = std::numeric_limits<float>::infinity();
  EXPECT_THROW(MakeTask("push", o), std::invalid_argument);
}

TEST(Task, DynamicsOptions) {
  TaskOptions o;
  o.gravity_scale = 0.5f;
  o.mass_scale = 2.0f;
  o.friction_scale = 0.5f;
  auto scaled = MakeTask("pick-place", o);
  auto plain = MakeTask("pick-place");
  const int obj = mj_name2id(plain->model(), mjOBJ_BODY, "obj");
  EXPECT_DOUBLE_EQ(scaled->model()->opt.gravity[2], 0.5 * plain->model()->opt.gravity[2]);
  EXPECT_NEAR(scaled->model()->body_mass[obj], 2 * plain->model()->body_mass[obj], 1e-12);
  EXPECT_NEAR(scaled->model()->geom_friction[0], 0.5 * plain->model()->geom_friction[0], 1e-12);

  // a 20 N wind along +x slides the 0.75 kg puck (friction 1: ~7.4 N)
  TaskOptions w;
  w.wind = {20, 0, 0};
  auto windy = MakeTask("pick-place", w);
  for (int i = 0; i < 10; ++i) {
    windy->Step({0, 0, 1, -1});
    plain->Step({0, 0, 1, -1});
  }
  EXPECT_GT(windy->info().object[0], plain->info().object[0] + 0.01);
}

TEST(Task, ButtonRestsAtTheTopUnderScaledGravityAndMass) {
  for (float g : {0.0f, 1.0f, 3.0f}) {
    TaskOptions o;
    o.gravity_scale = g;
    o.mass_scale = 2;
    auto t = MakeTask("button-press-topdown", o);
    for (int i = 0; i < 20; ++i) t->Step({0, 0, 0, 1});
    EXPECT_NEAR(t->info().object[2], 0.308, 0.002) << "gravity x" << g;
    EXPECT_FALSE(t->Step({0, 0, 0, 1}).success);
  }
}

TEST(Config, OptionsFromConfig) {
  mtq::config::EnvConfig c;
  TaskOptions d = OptionsFromConfig(c);
  EXPECT_EQ(d.novelty_radius, 0);
  EXPECT_FALSE(d.mask_goal);
  EXPECT_EQ(d.max_episode_steps, 500);
  EXPECT_EQ(d.gravity_scale, 1);
  EXPECT_EQ(d.wind, (std::array<float, 3>{0, 0, 0}));
  c.set_novelty_radius(0.3f);
  c.set_mask_goal(true);
  c.set_max_episode_steps(100000);
  c.mutable_dynamics()->set_gravity_scale(0.5f);
  c.mutable_dynamics()->set_friction_scale(2);
  c.mutable_dynamics()->set_mass_scale(3);
  for (float v : {1.0f, -2.0f, 0.5f}) c.mutable_dynamics()->add_wind(v);
  TaskOptions o = OptionsFromConfig(c);
  EXPECT_FLOAT_EQ(o.novelty_radius, 0.3f);
  EXPECT_TRUE(o.mask_goal);
  EXPECT_EQ(o.max_episode_steps, 100000);
  EXPECT_FLOAT_EQ(o.gravity_scale, 0.5f);
  EXPECT_FLOAT_EQ(o.friction_scale, 2);
  EXPECT_FLOAT_EQ(o.mass_scale, 3);
  EXPECT_EQ(o.wind, (std::array<float, 3>{1, -2, 0.5f}));
  c.mutable_dynamics()->add_wind(1);
  EXPECT_THROW(OptionsFromConfig(c), std::invalid_argument);
}

TEST(Task, PhysicsSettingsAreMetaWorlds) {
  for (const auto& n : TaskNames()) {
    auto t = MakeTask(n);
    const mjModel* m = t->model();
    EXPECT_EQ(m->opt.timestep, 0.0025) << n;
    EXPECT_EQ(m->opt.solver, mjSOL_NEWTON) << n;
    EXPECT_EQ(m->opt.cone, mjCONE_ELLIPTIC) << n;
    EXPECT_EQ(m->nu, 2) << n;
    for (int a = 0; a < 2; ++a) EXPECT_EQ(m->actuator_gainprm[10 * a], 400) << n;
    EXPECT_EQ(m->neq, 1) << n;
    EXPECT_EQ(m->eq_type[0], mjEQ_WELD) << n;
  }
}

}  // namespace
}  // namespace mtq::tasks
