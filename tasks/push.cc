// push (Meta-World sawyer_push_v2): move the cylinder along the table to a
// goal. Success: |obj - goal| <= 0.05.
#include "tasks/policy_util.h"
#include "tasks/puck_task.h"
#include "tasks/registry.h"
#include "tasks/reward.h"

namespace mtq::tasks::internal {
namespace {

using namespace reward;
using policy::Dist;
using policy::DistXY;

TaskSpec Spec() {
  TaskSpec s = PuckSpec("push");
  s.goal_range = {{-0.1, 0.8, 0.01}, {0.1, 0.9, 0.02}};
  s.goal_region = {{-0.4, 0.45, 0.0}, {0.4, 0.95, 0.05}};
  return s;
}

class Push : public PuckTask {
 public:
  Push(int id, const TaskOptions& o) : PuckTask(id, Spec(), o) {}

 protected:
  // Meta-World replaces the goal's z by the object's
  Vec3 GoalFor(const Layout& l) const override { return {l.goal[0], l.goal[1], l.object[2]}; }

  double Reward(const Action& a, bool* success) override {
    const double tcp_to_obj = Dist(obj_, tcp_);
    const double target_to_obj = Dist(obj_, goal_);
    const double in_place = Tolerance(target_to_obj, 0, 0.05, Dist(obj_init_, goal_));
    // generic _gripper_caging_reward(obj_radius 0.015, pad 0.05, xz 0.005, high density)
    const double pad_y[2] = {LeftPad()[1], RightPad()[1]};
    double caging_lr[2];
    for (int i = 0; i < 2; ++i) {
      const double margin = std::abs(std::abs(pad_y[i] - obj_init_[1]) - 0.05);
      caging_lr[i] = Tolerance(std::abs(pad_y[i] - obj_[1]), 0.015, 0.05, margin);
    }
    const double grasped = CagedGrasp(Hamacher(caging_lr[0], caging_lr[1]), a[3]);

    double r = 2 * grasped;
    if (tcp_to_obj < 0.02 && GripperOpening() > 0) r += 1 + r + 5 * in_place;
    if (target_to_obj < 0.05) r = 10;
    *success = target_to_obj <= 0.05;
    return r;
  }
};

// Meta-World's push policy grasps the puck and drags it along the table.
class PushPolicy : public ScriptedPolicy {
 public:
  Action Act(const Observation& o) override {
    const auto p = policy::Parse(o);
    if (const auto grasping = GraspPuck(p)) return *grasping;
    // Along the table at the goal's height (the puck's centre): relative to the
    // puck, a firm grasp would lift it a little more at every step.
    return policy::Move(p.hand, {p.goal[0], p.goal[1], p.goal[2] + 0.005}, 25, 1);
  }
};

}  // namespace

std::unique_ptr<Task> MakePush(int id, const TaskOptions& o) { return Create<Push>(id, o); }
std::unique_ptr<ScriptedPolicy> MakePushPolicy() { return std::make_unique<PushPolicy>(); }

}  // namespace mtq::tasks::internal
