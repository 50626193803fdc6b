// pick-place (Meta-World sawyer_pick_place_v2): grasp the cylinder and carry
// it to a goal in the air. Success: |obj - goal| <= 0.07.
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
  TaskSpec s = PuckSpec("pick-place");
  s.goal_range = {{-0.1, 0.8, 0.05}, {0.1, 0.9, 0.3}};
  s.goal_in_3d = true;
  s.goal_region = {{-0.4, 0.45, 0.05}, {0.4, 0.95, 0.35}};
  return s;
}

class PickPlace : public PuckTask {
 public:
  PickPlace(int id, const TaskOptions& o) : PuckTask(id, Spec(), o) {}

 protected:
  double Reward(const Action& a, bool* success) override {
    const double obj_to_target = Dist(obj_, goal_);
    const double tcp_to_obj = Dist(obj_, tcp_);
    const double in_place =
        Tolerance(obj_to_target, 0, 0.05, Dist(obj_init_, goal_), Sigmoid::kLongTail);
    // gripper caging (pick-place's own version of _gripper_caging_reward)
    const Vec3 lp = LeftPad(), rp = RightPad();
    const double right_margin = std::abs(std::abs(obj_[1] - right_pad_init_[1]) - 0.05);
    const double left_margin = std::abs(std::abs(obj_[1] - left_pad_init_[1]) - 0.05);
    const double right_caging = Tolerance(obj_[1] - rp[1], 0.015, 0.05, right_margin);
    const double left_caging = Tolerance(lp[1] - obj_[1], 0.015, 0.05, left_margin);
    const double grasp = CagedGrasp(Hamacher(left_caging, right_caging), a[3]);

    double r = Hamacher(grasp, in_place);
    if (tcp_to_obj < 0.02 && GripperOpening() > 0 && obj_[2] - 0.01 > obj_init_[2]) {
      r += 1 + 5 * in_place;
    }
    if (obj_to_target < 0.05) r = 10;
    *success = obj_to_target <= 0.07;
    return r;
  }
};

// Approach above the object, descend, close, carry to the goal.
class PickPlacePolicy : public ScriptedPolicy {
 public:
  Action Act(const Observation& o) override {
    const auto p = policy::Parse(o);
    if (const auto grasping = GraspPuck(p)) return *grasping;
    return policy::Move(p.hand, p.goal, 25, 1);
  }
};

}  // namespace

std::unique_ptr<Task> MakePickPlace(int id, const TaskOptions& o) {
  return Create<PickPlace>(id, o);
}
std::unique_ptr<ScriptedPolicy> MakePickPlacePolicy() {
  return std::make_unique<PickPlacePolicy>();
}

}  // namespace mtq::tasks::internal
