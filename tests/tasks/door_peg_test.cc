// door-open and peg-insert-side do what their success says: the door swings
// on its hinge, the peg's head ends inside the block's hole, and the block
// and the closed door are solid.
#include <cmath>

#include <gtest/gtest.h>

#include "tasks/policy_util.h"
#include "tasks/task.h"

namespace mtq::tasks {
namespace {

double DoorAngle(Task& t) {
  const int j = mj_name2id(t.model(), mjOBJ_JOINT, "doorjoint");
  return t.data()->qpos[t.model()->jnt_qposadr[j]];
}

Vec3 Site(Task& t, const char* name) {
  const mjtNum* p = t.data()->site_xpos + 3 * mj_name2id(t.model(), mjOBJ_SITE, name);
  return {p[0], p[1], p[2]};
}

// A random layout of `task`, its expert run to the first success; false if
// the episode ended without one.
bool ExpertSucceeds(Task& t, ScriptedPolicy& expert, uint64_t seed) {
  t.Reset(seed);
  expert.Reset();
  for (int i = 0; i < 500; ++i) {
    if (t.Step(expert.Act(t.observation())).success) return true;
  }
  return false;
}

std::unique_ptr<Task> RandomLayouts(const char* name) {
  TaskOptions o;
  o.layout = LayoutKind::kMetaWorld;
  return MakeTask(name, o);
}

TEST(DoorOpen, TheExpertSwingsTheDoorOpenOnItsHinge) {
  auto t = RandomLayouts("door-open");
  auto expert = MakeScriptedPolicy("door-open");
  for (uint64_t seed = 0; seed < 5; ++seed) {
    ASSERT_TRUE(ExpertSucceeds(*t, *expert, seed)) << "seed " << seed;
    // opened by 76-102 degrees, towards the robot
    EXPECT_LT(DoorAngle(*t), -1.3) << "seed " << seed;
    EXPECT_GT(DoorAngle(*t), -1.8) << "seed " << seed;
    EXPECT_LT(t->info().object[1], t->layout().object[1] - 0.3);
  }
}

TEST(DoorOpen, PushingTheClosedDoorKeepsItShut) {
  auto t = MakeTask("door-open");
  const Vec3 base = t->layout().object;
  // a spot on the door's face between the hinge and the stem, 1 cm in front of it
  const Vec3 spot = {base[0] - 0.04, base[1] - 0.11 - 0.025, base[2]};
  double most_open = 0, most_shut = 0;
  for (int i = 0; i < 200; ++i) {
    const Vec3 hand = t->info().tcp;
    const Vec3 to = i < 60
                        ? Vec3{spot[0], spot[1] - 0.05, spot[2] + 0.05}
                        : (i < 100 ? policy::Add(spot, 0, -0.05, 0) : policy::Add(spot, 0, 0.1, 0));
    t->Step(policy::Move(hand, to, 25, 1));
    most_open = std::min(most_open, DoorAngle(*t));
    most_shut = std::max(most_shut, DoorAngle(*t));
  }
  EXPECT_GT(most_open, -0.01);
  EXPECT_LT(most_shut, 0.05);  // the hinge's limit holds it
  // The mocap runs ahead of a blocked hand (Meta-World's control), so the
  // weld presses the hand into the door; it never gets behind it.
  EXPECT_LT(t->info().tcp[1], base[1] - 0.09);
  EXPECT_GT(t->info().tcp[1], spot[1] - 0.01);
}

TEST(PegInsertSide, SuccessPutsTheHeadInsideTheHole) {
  auto t = RandomLayouts("peg-insert-side");
  auto expert = MakeScriptedPolicy("peg-insert-side");
  for (uint64_t seed = 0; seed < 5; ++seed) {
    ASSERT_TRUE(ExpertSucceeds(*t, *expert, seed)) << "seed " << seed;
    const Vec3 head = Site(*t, "pegHead"), hole = Site(*t, "hole");  // hole: the mouth's centre
    EXPECT_LT(head[0] - 0.02, hole[0]) << "seed " << seed;           // the peg's tip past the mouth
    EXPECT_LT(std::abs(head[1] - hole[1]), 0.03 - 0.015) << "seed " << seed;
    EXPECT_LT(std::abs(head[2] - hole[2]), 0.03 - 0.015) << "seed " << seed;
  }
}

TEST(PegInsertSide, TheBlockStopsAPegDrivenIntoItsFaceBelowTheHole) {
  auto t = MakeTask("peg-insert-side");
  auto expert = MakeScriptedPolicy("peg-insert-side");
  const double start_z = t->info().object[2];
  int i = 0;
  for (; i < 200 && t->info().object[2] < start_z + 0.02; ++i) {
    t->Step(expert->Act(t->observation()));  // until it has lifted the peg
  }
  ASSERT_LT(i, 200);
  const Vec3 mouth = Site(*t, "hole");
  double least_x = 1;
  for (int k = 0; k < 150; ++k) {
    const Vec3 head = Site(*t, "pegHead");
    t->Step(policy::Move(head, {mouth[0] - 0.1, mouth[1], 0.05}, 25, 1));
    least_x = std::min(least_x, Site(*t, "pegHead")[0]);
  }
  // The peg's tip is 2 cm beyond its head site. The kp-400 fingers press it
  // about 1 cm into the face before the grasp slips, and it ends at the face.
  EXPECT_GT(least_x - 0.02, mouth[0] - 0.015);
  EXPECT_GT(Site(*t, "pegHead")[0] - 0.02, mouth[0] - 0.005);
  EXPECT_FALSE(t->info().success);
}

}  // namespace
}  // namespace mtq::tasks
