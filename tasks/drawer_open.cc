// drawer-open (Meta-World sawyer_drawer_open_v2): pull the handle along -y
// to the target (0.19 of travel). Success: |handle - target| <= 0.03.
#include "tasks/policy_util.h"
#include "tasks/registry.h"
#include "tasks/reward.h"

namespace mtq::tasks::internal {
namespace {

using namespace reward;
using policy::Dist;
using policy::DistXY;

constexpr double kMaxDist = 0.2;

TaskSpec Spec() {
  TaskSpec s;
  s.name = "drawer-open";
  s.scene = "drawer.xml";
  s.hand_init = {0, 0.6, 0.2};
  s.object_range = {{-0.1, 0.9, 0.0}, {0.1, 0.9, 0.0}};
  s.object_region = {{-0.4, 0.81, 0.0}, {0.4, 1.0, 0.0}};
  s.object_body = "drawer";
  s.object_site = "handleStart";
  return s;
}

class DrawerOpen : public Task {
 public:
  DrawerOpen(int id, const TaskOptions& o)
      : Task(id, Spec(), o), base_(BodyId("drawer_base")), slide_(JointQposAdr("drawer_slide")) {}

 protected:
  // Meta-World: obj_init_pos + (0, -0.16 - maxDist, 0.09)
  Vec3 GoalFor(const Layout& l) const override {
    return {l.object[0], l.object[1] - 0.16 - kMaxDist, l.object[2] + 0.09};
  }

  void Place(const Layout& l) override {
    for (int i = 0; i < 3; ++i) model_->body_pos[3 * base_ + i] = l.object[i];
    data_->qpos[slide_] = 0;
  }

  double Reward(const Action&, bool* success) override {
    const double handle_error = Dist(obj_, goal_);
    const double opening = Tolerance(handle_error, 0, 0.02, kMaxDist);
    const Vec3 handle_init = {goal_[0], goal_[1] + kMaxDist, goal_[2]};
    auto scaled = [](const Vec3& a, const Vec3& b) {
      return std::sqrt(9 * (a[0] - b[0]) * (a[0] - b[0]) + 9 * (a[1] - b[1]) * (a[1] - b[1]) +
                       (a[2] - b[2]) * (a[2] - b[2]));
    };
    const double caging = Tolerance(scaled(obj_, tcp_), 0, 0.01, scaled(handle_init, tcp_init_));
    *success = handle_error <= 0.03;
    return 5 * (caging + opening);
  }

 private:
  int base_, slide_;
};

// Descend open around the handle bar, close to cage it, pull along -y.
class DrawerOpenPolicy : public ScriptedPolicy {
 public:
  Action Act(const Observation& o) override {
    const auto p = policy::Parse(o);
    const Vec3& h = p.obj;
    if (DistXY(p.hand, h) > 0.015) {
      return policy::Move(p.hand, policy::Add(h, 0, 0, 0.08), 25, -1);  // above
    }
    if (std::abs(p.hand[2] - h[2]) > 0.01) return policy::Move(p.hand, h, 25, -1);  // descend
    if (p.grip > 0.35) return policy::Move(p.hand, h, 25, 1);                       // cage the bar
    return policy::Move(p.hand, {h[0], p.goal[1], h[2]}, 25, 1);                    // pull
  }
};

}  // namespace

std::unique_ptr<Task> MakeDrawerOpen(int id, const TaskOptions& o) {
  return Create<DrawerOpen>(id, o);
}
std::unique_ptr<ScriptedPolicy> MakeDrawerOpenPolicy() {
  return std::make_unique<DrawerOpenPolicy>();
}

}  // namespace mtq::tasks::internal
