// window-open (Meta-World sawyer_window_open_v2): push the sash handle along
// +x by 0.2. Success: |handle_x - target_x| <= 0.05.
#include "tasks/policy_util.h"
#include "tasks/registry.h"
#include "tasks/reward.h"

namespace mtq::tasks::internal {
namespace {

using namespace reward;
using policy::Dist;

TaskSpec Spec() {
  TaskSpec s;
  s.name = "window-open";
  s.scene = "window.xml";
  s.hand_init = {0, 0.4, 0.2};
  s.object_range = {{-0.1, 0.7, 0.16}, {0.1, 0.9, 0.16}};
  s.object_region = {{-0.4, 0.6, 0.16}, {0.2, 1.0, 0.16}};
  s.object_body = "sash";
  s.object_site = "handleOpenStart";
  return s;
}

class WindowOpen : public Task {
 public:
  WindowOpen(int id, const TaskOptions& o)
      : Task(id, Spec(), o), window_(BodyId("window")), slide_(JointQposAdr("window_slide")) {}

 protected:
  Vec3 GoalFor(const Layout& l) const override {
    return {l.object[0] + 0.2, l.object[1], l.object[2]};
  }

  void Place(const Layout& l) override {
    for (int i = 0; i < 3; ++i) model_->body_pos[3 * window_ + i] = l.object[i];
    data_->qpos[slide_] = 0;
  }

  double Reward(const Action&, bool* success) override {
    const double target_to_obj = std::abs(obj_[0] - goal_[0]);
    const double target_to_obj_init = std::abs(layout_.object[0] - goal_[0]);  // 0.2
    const double in_place = Tolerance(target_to_obj, 0, 0.05, std::abs(target_to_obj_init - 0.05));
    const double reach =
        Tolerance(Dist(obj_, tcp_), 0, 0.02, std::abs(Dist(obj_init_, tcp_init_) - 0.02));
    *success = target_to_obj <= 0.05;
    return 10 * Hamacher(reach, in_place);
  }

 private:
  int window_, slide_;
};

// Line up in front of the handle, move in beside it, push along +x.
class WindowOpenPolicy : public ScriptedPolicy {
 public:
  Action Act(const Observation& o) override {
    const auto p = policy::Parse(o);
    const Vec3& a = p.obj;  // TCP spot: on the handle point, left of the plate
    const double dx = p.hand[0] - a[0], dy = p.hand[1] - a[1], dz = p.hand[2] - a[2];
    const Vec3 front = policy::Add(a, 0, -0.08, 0);
    if (std::abs(dy) <= 0.015 && std::abs(dz) < 0.02 && dx > -0.02 && dx < 0.03) {
      return policy::Move(p.hand, {p.goal[0] + 0.005, a[1], a[2]}, 25, 1);  // push
    }
    if (dy < -0.015 && std::abs(dx) < 0.005 && std::abs(dz) < 0.01) {
      return policy::Move(p.hand, a, 25, 1);  // move in
    }
    return policy::Move(p.hand, front, 25, 1);  // line up
  }
};

}  // namespace

std::unique_ptr<Task> MakeWindowOpen(int id, const TaskOptions& o) {
  return Create<WindowOpen>(id, o);
}
std::unique_ptr<ScriptedPolicy> MakeWindowOpenPolicy() {
  return std::make_unique<WindowOpenPolicy>();
}

}  // namespace mtq::tasks::internal
