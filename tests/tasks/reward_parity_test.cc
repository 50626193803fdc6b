// Reward parity with Meta-World v2 where the gripper's geometry matters: the
// caging reward of push and pick-place reads the pad positions, so the pads
// must sit where Meta-World's do relative to the hand, and the reward in a
// few reference states must be Meta-World's.
//
// The reference rewards were measured in Meta-World v2.0.0's own scenes
// (sawyer_push_v2, sawyer_pick_place_v2) simulated in MuJoCo 2.2.2, with the
// object at its training position and the hand put in each state (the
// pads' audit). They follow from Meta-World's formulas: e.g. open and 3 cm above the
// puck, caging_y = 1 (both pads 0.047 m from the puck, inside (0.015, 0.05)),
// caging_xz = long_tail(0.025 / 0.13) = 0.75, grasped = caging / 2 (not
// gripping), reward = 2 * grasped ~ 0.75-0.82. Our scene differs in finger
// shape and TCP height by millimetres, hence the 0.12 tolerance.
#include <gtest/gtest.h>

#include <cmath>

#include "tasks/policy_util.h"
#include "tasks/task.h"

namespace mtq::tasks {
namespace {

constexpr float kOpen = -1.f, kClose = 1.f;

struct Pads {
  double left_y, right_y, hand_y;
};

Pads PadsOf(Task& t) {
  const mjModel* m = t.model();
  const mjData* d = t.data();
  const int l = mj_name2id(m, mjOBJ_SITE, "leftpad"), r = mj_name2id(m, mjOBJ_SITE, "rightpad");
  const int hand = mj_name2id(m, mjOBJ_BODY, "hand");
  return {d->site_xpos[3 * l + 1], d->site_xpos[3 * r + 1], d->xpos[3 * hand + 1]};
}

// Moves the TCP to `target` with the gripper held at `grip` until it is
// within 0.5 mm and the fingers have settled; returns the last step.
StepResult MoveTo(Task& t, const Vec3& target, float grip, int max_steps = 150) {
  StepResult r;
  for (int i = 0; i < max_steps; ++i) {
    const auto p = policy::Parse(t.observation());
    r = t.Step(policy::Move(p.hand, target, 25, grip));
    if (i > 40 && policy::Dist(policy::Parse(t.observation()).hand, target) < 5e-4) break;
  }
  return r;
}

std::unique_ptr<Task> AtTraining(const std::string& name) {
  TaskOptions o;
  o.max_episode_steps = 2000;
  auto t = MakeTask(name, o);
  t->Reset(1);
  return t;
}

Vec3 ObjectOf(const Task& t) { return policy::Parse(t.observation()).obj; }

// Meta-World's pads, open: 0.047 m either side of the hand, inside the
// caging band (0.015, 0.05); on the puck (radius 0.02): inside; closed with
// nothing between them: below 0.015.
TEST(PadGeometry, OpenInsideTheCagingBandClosedBelowIt) {
  for (const char* name : {"push", "pick-place"}) {
    auto t = AtTraining(name);
    const Vec3 obj = ObjectOf(*t);
    MoveTo(*t, policy::Add(obj, 0, 0, 0.08), kOpen);
    Pads p = PadsOf(*t);
    for (double y : {p.left_y, p.right_y}) {
      EXPECT_GT(std::abs(y - p.hand_y), 0.015) << name << " open";
      EXPECT_LT(std::abs(y - p.hand_y), 0.05) << name << " open";
    }
    MoveTo(*t, policy::Add(obj, 0, 0, 0.08), kClose);
    p = PadsOf(*t);
    for (double y : {p.left_y, p.right_y}) {
      EXPECT_LT(std::abs(y - p.hand_y), 0.015) << name << " closed empty";
    }
    MoveTo(*t, policy::Add(obj, 0, 0, 0.08), kOpen);
    MoveTo(*t, obj, kOpen);
    for (int i = 0; i < 30; ++i) t->Step({0, 0, 0, kClose});  // closes on the puck
    p = PadsOf(*t);
    const double obj_y = ObjectOf(*t)[1];
    for (double y : {p.left_y, p.right_y}) {
      EXPECT_GT(std::abs(y - obj_y), 0.015) << name << " on the puck";
      EXPECT_LT(std::abs(y - obj_y), 0.05) << name << " on the puck";
    }
  }
}

TEST(RewardParity, PushReferenceStates) {
  auto t = AtTraining("push");
  const Vec3 obj = ObjectOf(*t);
  // Open gripper, TCP 3 cm above the puck, aligned in y: Meta-World 0.82.
  StepResult r = MoveTo(*t, policy::Add(obj, 0, 0, 0.03), kOpen);
  EXPECT_NEAR(r.reward, 0.82, 0.12) << "open, 3 cm above";
  // Open gripper, TCP at the puck: Meta-World 3.76.
  r = MoveTo(*t, obj, kOpen);
  EXPECT_NEAR(r.reward, 3.76, 0.12) << "open, at the puck";
  // The same, closing (a3 = +1): Meta-World 5.75 at the first step.
  r = t->Step({0, 0, 0, kClose});
  EXPECT_NEAR(r.reward, 5.75, 0.12) << "closing at the puck";
  // Closed gripper 3 cm above the puck (a fresh episode): Meta-World 0.70.
  t->Reset(1);
  r = MoveTo(*t, policy::Add(obj, 0, 0, 0.03), kClose);
  EXPECT_NEAR(r.reward, 0.70, 0.12) << "closed, 3 cm above";
}

TEST(RewardParity, PickPlaceOpenHover) {
  auto t = AtTraining("pick-place");
  const Vec3 obj = ObjectOf(*t);
  // Open gripper, TCP 3 cm above the puck: Meta-World 0.12.
  const StepResult r = MoveTo(*t, policy::Add(obj, 0, 0, 0.03), kOpen);
  EXPECT_NEAR(r.reward, 0.12, 0.05) << "open, 3 cm above";
}

}  // namespace
}  // namespace mtq::tasks
