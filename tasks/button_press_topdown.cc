// button-press-topdown (Meta-World sawyer_button_press_topdown_v2): press
// the button down by 0.0935. Success: |button_z - target_z| <= 0.02.
#include "tasks/policy_util.h"
#include "tasks/registry.h"
#include "tasks/reward.h"

namespace mtq::tasks::internal {
namespace {

using namespace reward;
using policy::Dist;
using policy::DistXY;

constexpr double kTopAboveBase = 0.193;  // button top at rest, above the box base
constexpr double kPressDepth = 0.0935;

TaskSpec Spec() {
  TaskSpec s;
  s.name = "button-press-topdown";
  s.scene = "button.xml";
  s.hand_init = {0, 0.4, 0.2};
  s.object_range = {{-0.1, 0.8, 0.115}, {0.1, 0.9, 0.115}};
  s.object_region = {{-0.4, 0.55, 0.115}, {0.4, 1.0, 0.115}};
  s.object_body = "button";
  s.object_site = "buttonStart";
  return s;
}

class ButtonPressTopdown : public Task {
 public:
  ButtonPressTopdown(int id, const TaskOptions& o)
      : Task(id, Spec(), o), box_(BodyId("box")), joint_(JointQposAdr("btnbox_joint")) {
    // the weak spring (stiffness 0.5) is preloaded to hold the button's weight
    // at the top (springref 0.4 in the scene); keep that under scaled gravity/mass
    model_->qpos_spring[joint_] *= o.gravity_scale * o.mass_scale;
  }

 protected:
  Vec3 GoalFor(const Layout& l) const override {
    return {l.object[0], l.object[1], l.object[2] + kTopAboveBase - kPressDepth};
  }

  void Place(const Layout& l) override {
    for (int i = 0; i < 3; ++i) model_->body_pos[3 * box_ + i] = l.object[i];
    data_->qpos[joint_] = 0;
  }

  void OnReset() override { obj_to_target_init_ = std::abs(goal_[2] - obj_init_[2]); }

  double Reward(const Action&, bool* success) override {
    const double tcp_to_obj = Dist(obj_, tcp_);
    const double obj_to_target = std::abs(goal_[2] - obj_[2]);
    const double near = Tolerance(tcp_to_obj, 0, 0.01, Dist(obj_, tcp_init_));
    const double pressed = Tolerance(obj_to_target, 0, 0.005, obj_to_target_init_);
    double r = 5 * Hamacher(1 - GripperOpening(), near);
    if (tcp_to_obj <= 0.03) r += 5 * pressed;
    *success = obj_to_target <= 0.02;
    return r;
  }

 private:
  int box_, joint_;
  double obj_to_target_init_ = kPressDepth;
};

// Gripper closed: go above the button, then press down past the target.
class ButtonPressTopdownPolicy : public ScriptedPolicy {
 public:
  Action Act(const Observation& o) override {
    const auto p = policy::Parse(o);
    const Vec3& b = p.obj;
    if (DistXY(p.hand, b) > 0.01) return policy::Move(p.hand, policy::Add(b, 0, 0, 0.05), 25, 1);
    return policy::Move(p.hand, {b[0], b[1], p.goal[2] + 0.003}, 25, 1);
  }
};

}  // namespace

std::unique_ptr<Task> MakeButtonPressTopdown(int id, const TaskOptions& o) {
  return Create<ButtonPressTopdown>(id, o);
}
std::unique_ptr<ScriptedPolicy> MakeButtonPressTopdownPolicy() {
  return std::make_unique<ButtonPressTopdownPolicy>();
}

}  // namespace mtq::tasks::internal
