// door-open (Meta-World sawyer_door_v2, "door-open-v2"): swing the safe's
// door open towards the robot by its handle. Success: the handle's x within
// 0.08 of the target, base + (-0.3, -0.45, 0), i.e. the door opened between
// about 76 and 102 degrees.
#include <cmath>

#include "tasks/policy_util.h"
#include "tasks/registry.h"
#include "tasks/reward.h"

namespace mtq::tasks::internal {
namespace {

using namespace reward;
using policy::Dist;

constexpr double kPi = 3.14159265358979323846;
// The hinge relative to the safe's base, and the handle bar's centre and the
// expert's hook point (between the bar and the door, beside the stem) in the
// door's frame (x along the closed door, y out of the safe).
constexpr double kHingeX = -0.185, kHingeY = -0.1;
constexpr double kHandleX = 0.38, kHandleY = -0.12, kHandleHalfLength = 0.065;
constexpr double kHookX = 0.355, kHookY = -0.075;
// Meta-World: target = obj_init_pos + (-0.3, -0.45, 0).
constexpr double kTargetX = -0.3, kTargetY = -0.45;

TaskSpec Spec() {
  TaskSpec s;
  s.name = "door-open";
  s.scene = "door.xml";
  s.hand_init = {0, 0.6, 0.2};
  s.object_range = {{0.0, 0.85, 0.15}, {0.1, 0.95, 0.15}};
  s.object_region = {{-0.3, 0.85, 0.15}, {0.3, 1.0, 0.15}};
  s.object_body = "door_link";
  s.object_site = "handle";
  return s;
}

// The point (x, y) of the door's frame at door angle theta, in world x-y,
// for a door whose hinge is at (hx, hy).
Vec3 OnDoor(double hx, double hy, double z, double theta, double x, double y) {
  const double c = std::cos(theta), s = std::sin(theta);
  return {hx + c * x - s * y, hy + s * x + c * y, z};
}

class DoorOpen : public Task {
 public:
  DoorOpen(int id, const TaskOptions& o)
      : Task(id, Spec(), o), base_(BodyId("door")), hinge_(JointQposAdr("doorjoint")) {}

 protected:
  Vec3 GoalFor(const Layout& l) const override {
    return {l.object[0] + kTargetX, l.object[1] + kTargetY, l.object[2]};
  }

  // The closed door's handle bar at least 8 cm from where the TCP starts.
  bool LayoutFits(const Layout& l) const override {
    const double y = l.object[1] + kHingeY + kHandleY;
    const double x0 = l.object[0] + kHingeX + kHandleX - kHandleHalfLength;
    const double x1 = l.object[0] + kHingeX + kHandleX + kHandleHalfLength;
    const double hx = spec().hand_init[0], hy = spec().hand_init[1];
    const double dx = hx < x0 ? x0 - hx : (hx > x1 ? hx - x1 : 0);
    return std::hypot(dx, hy - y) >= 0.08;
  }

  void Place(const Layout& l) override {
    for (int i = 0; i < 3; ++i) model_->body_pos[3 * base_ + i] = l.object[i];
    data_->qpos[hinge_] = 0;
  }

  double Reward(const Action& a, bool* success) override {
    const double theta = data_->qpos[hinge_];
    const Vec3& hand = tcp_;
    const Vec3 door = {obj_[0] - 0.05, obj_[1], obj_[2]};
    // a funnel around the handle keeps the hand above it until it is close
    const double radius = std::hypot(hand[0] - door[0], hand[1] - door[1]);
    const double floor = radius <= 0.12 ? 0.0 : 0.04 * std::log(radius - 0.12) + 0.4;
    const double above_floor =
        hand[2] >= floor ? 1.0 : Tolerance(floor - hand[2], 0, 0.01, floor / 2);
    const Vec3 spot = {door[0] + 0.05, door[1] + 0.03, door[2] - 0.01};
    const double in_place = Tolerance(Dist(hand, spot), 0, 0.06, 0.5);
    const double ready = Hamacher(above_floor, in_place);
    const double opened = 0.2 * (theta < -kPi / 90 ? 1.0 : 0.0) +
                          0.8 * Tolerance(kPi / 2 + kPi / 6 + theta, 0, 0.5, kPi / 3);
    const double grab = (Clip(a[3], -1, 1) + 1) / 2;
    *success = std::abs(obj_[0] - goal_[0]) <= 0.08;
    if (*success) return 10;
    return 2 * Hamacher(ready, grab) + 8 * opened;
  }

 private:
  int base_, hinge_;
};

// Over the hook point (between the bar and the door, beside the stem), down,
// then round the hinge: the hand leads the hook point by half a radian until
// the door stands at 90 degrees. The hinge comes from the goal, the door's
// angle from the handle.
class DoorOpenPolicy : public ScriptedPolicy {
 public:
  Action Act(const Observation& o) override {
    const auto p = policy::Parse(o);
    const double hx = p.goal[0] - kTargetX + kHingeX, hy = p.goal[1] - kTargetY + kHingeY;
    const double theta = std::atan2(p.obj[1] - hy, p.obj[0] - hx) - std::atan2(kHandleY, kHandleX);
    const double z = p.obj[2];
    const Vec3 hook = OnDoor(hx, hy, z, theta, kHookX, kHookY);
    // the hand in the door's frame
    const double c = std::cos(theta), s = std::sin(theta);
    const double qx = c * (p.hand[0] - hx) + s * (p.hand[1] - hy);
    const double qy = -s * (p.hand[0] - hx) + c * (p.hand[1] - hy);
    const bool behind_bar = qx > 0.34 && qx < 0.44 && qy > kHandleY + 0.02 && qy < -0.04;
    if (behind_bar && std::abs(p.hand[2] - z) < 0.02) {
      const double to = std::max(theta - 0.5, -kPi / 2);
      return policy::Move(p.hand, OnDoor(hx, hy, z, to, kHookX, kHookY), 25, 1);
    }
    if (std::hypot(p.hand[0] - hook[0], p.hand[1] - hook[1]) > 0.012) {
      if (p.hand[2] < z + 0.05) {  // up first: the bar is at the hand's height
        return policy::Move(p.hand, {p.hand[0], p.hand[1], z + 0.08}, 25, 1);
      }
      return policy::Move(p.hand, policy::Add(hook, 0, 0, 0.08), 25, 1);
    }
    return policy::Move(p.hand, hook, 25, 1);  // down behind the bar
  }
};

}  // namespace

std::unique_ptr<Task> MakeDoorOpen(int id, const TaskOptions& o) { return Create<DoorOpen>(id, o); }
std::unique_ptr<ScriptedPolicy> MakeDoorOpenPolicy() { return std::make_unique<DoorOpenPolicy>(); }

}  // namespace mtq::tasks::internal
