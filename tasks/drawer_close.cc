// drawer-close (Meta-World sawyer_drawer_close_v2): the drawer starts open by
// 0.15; push the handle along +y to the closed position. Success: d <= 0.065.
#include "tasks/policy_util.h"
#include "tasks/registry.h"
#include "tasks/reward.h"

namespace mtq::tasks::internal {
namespace {

using namespace reward;
using policy::Dist;

constexpr double kMaxDist = 0.15;

TaskSpec Spec() {
  TaskSpec s;
  s.name = "drawer-close";
  s.scene = "drawer.xml";
  s.hand_init = {0, 0.6, 0.2};
  s.object_range = {{-0.1, 0.9, 0.0}, {0.1, 0.9, 0.0}};
  s.object_region = {{-0.4, 0.81, 0.0}, {0.4, 1.0, 0.0}};
  s.object_body = "drawer";
  s.object_site = "handleStart";
  return s;
}

class DrawerClose : public Task {
 public:
  DrawerClose(int id, const TaskOptions& o)
      : Task(id, Spec(), o), base_(BodyId("drawer_base")), slide_(JointQposAdr("drawer_slide")) {}

 protected:
  // the handle of the closed drawer
  Vec3 GoalFor(const Layout& l) const override {
    return {l.object[0], l.object[1] - 0.17, l.object[2] + 0.09};
  }

  void Place(const Layout& l) override {
    for (int i = 0; i < 3; ++i) model_->body_pos[3 * base_ + i] = l.object[i];
    data_->qpos[slide_] = -kMaxDist;
  }

  double Reward(const Action& a, bool* success) override {
    const double d = Dist(obj_, goal_);
    const double d_init = Dist(obj_init_, goal_);
    const double in_place = Tolerance(d, 0, 0.05, std::abs(d_init - 0.05));
    const double reach_dist =
        Tolerance(Dist(obj_, tcp_), 0, 0.005, std::abs(Dist(obj_init_, tcp_init_) - 0.005),
                  Sigmoid::kGaussian);
    const double reach = Hamacher(reach_dist, Clip(a[3], 0, 1));
    double r = Hamacher(reach, in_place);
    if (d <= 0.05 + 0.015) r = 1;
    *success = d <= 0.065;
    return 10 * r;
  }

 private:
  int base_, slide_;
};

// Gripper closed: go over and in front of the handle, descend, push along +y.
class DrawerClosePolicy : public ScriptedPolicy {
 public:
  Action Act(const Observation& o) override {
    const auto p = policy::Parse(o);
    const Vec3& h = p.obj;
    const double dx = p.hand[0] - h[0], dy = p.hand[1] - h[1], dz = p.hand[2] - h[2];
    const bool engaged = std::abs(dx) < 0.02 && std::abs(dz) < 0.015 && dy < -0.02;
    if (dy > -0.02 && !engaged) {
      return policy::Move(p.hand, policy::Add(h, 0, -0.05, 0.07), 25, 1);  // over, in front
    }
    if (std::abs(dx) > 0.01 || std::abs(dz) > 0.01) {
      return policy::Move(p.hand, policy::Add(h, 0, -0.05, 0), 25, 1);  // line up
    }
    return policy::Move(p.hand, {h[0], p.goal[1] + 0.01, h[2]}, 25, 1);  // push
  }
};

}  // namespace

std::unique_ptr<Task> MakeDrawerClose(int id, const TaskOptions& o) {
  return Create<DrawerClose>(id, o);
}
std::unique_ptr<ScriptedPolicy> MakeDrawerClosePolicy() {
  return std::make_unique<DrawerClosePolicy>();
}

}  // namespace mtq::tasks::internal
