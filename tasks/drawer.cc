// drawer-open and drawer-close (Meta-World sawyer_drawer_open_v2 and
// sawyer_drawer_close_v2): one drawer on a slide in a fixed box.
//   drawer-open:  pull the handle along -y to the target (0.19 of travel).
//                 Success: |handle - target| <= 0.03.
//   drawer-close: the drawer starts open by 0.15; push the handle along +y to
//                 the closed position. Success: d <= 0.065.
// They share the scene, its layout and placement (class Drawer); their
// rewards and experts are Meta-World's, which differ.
#include "tasks/policy_util.h"
#include "tasks/registry.h"
#include "tasks/reward.h"

namespace mtq::tasks::internal {
namespace {

using namespace reward;
using policy::Dist;
using policy::DistXY;

constexpr double kOpenTravel = 0.2;   // drawer-open's maxDist
constexpr double kClosedFrom = 0.15;  // drawer-close starts open by this

TaskSpec Spec(const char* name) {
  TaskSpec s;
  s.name = name;
  s.scene = "drawer.xml";
  s.hand_init = {0, 0.6, 0.2};
  s.object_range = {{-0.1, 0.9, 0.0}, {0.1, 0.9, 0.0}};
  s.object_region = {{-0.4, 0.81, 0.0}, {0.4, 1.0, 0.0}};
  s.object_body = "drawer";
  s.object_site = "handleStart";
  return s;
}

// The drawer box at the layout's object position, the slide at `start_q`.
class Drawer : public Task {
 protected:
  Drawer(int id, const TaskOptions& o, const char* name, double start_q)
      : Task(id, Spec(name), o),
        start_q_(start_q),
        base_(BodyId("drawer_base")),
        slide_(JointQposAdr("drawer_slide")) {}

  void Place(const Layout& l) override {
    for (int i = 0; i < 3; ++i) model_->body_pos[3 * base_ + i] = l.object[i];
    data_->qpos[slide_] = start_q_;
  }

 private:
  double start_q_;
  int base_, slide_;
};

class DrawerOpen : public Drawer {
 public:
  DrawerOpen(int id, const TaskOptions& o) : Drawer(id, o, "drawer-open", 0) {}

 protected:
  // Meta-World: obj_init_pos + (0, -0.16 - maxDist, 0.09)
  Vec3 GoalFor(const Layout& l) const override {
    return {l.object[0], l.object[1] - 0.16 - kOpenTravel, l.object[2] + 0.09};
  }

  double Reward(const Action&, bool* success) override {
    const double handle_error = Dist(obj_, goal_);
    const double opening = Tolerance(handle_error, 0, 0.02, kOpenTravel);
    const Vec3 handle_init = {goal_[0], goal_[1] + kOpenTravel, goal_[2]};
    auto scaled = [](const Vec3& a, const Vec3& b) {
      return std::sqrt(9 * (a[0] - b[0]) * (a[0] - b[0]) + 9 * (a[1] - b[1]) * (a[1] - b[1]) +
                       (a[2] - b[2]) * (a[2] - b[2]));
    };
    const double caging = Tolerance(scaled(obj_, tcp_), 0, 0.01, scaled(handle_init, tcp_init_));
    *success = handle_error <= 0.03;
    return 5 * (caging + opening);
  }
};

class DrawerClose : public Drawer {
 public:
  DrawerClose(int id, const TaskOptions& o) : Drawer(id, o, "drawer-close", -kClosedFrom) {}

 protected:
  // the handle of the closed drawer
  Vec3 GoalFor(const Layout& l) const override {
    return {l.object[0], l.object[1] - 0.17, l.object[2] + 0.09};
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

std::unique_ptr<Task> MakeDrawerOpen(int id, const TaskOptions& o) {
  return Create<DrawerOpen>(id, o);
}
std::unique_ptr<ScriptedPolicy> MakeDrawerOpenPolicy() {
  return std::make_unique<DrawerOpenPolicy>();
}
std::unique_ptr<Task> MakeDrawerClose(int id, const TaskOptions& o) {
  return Create<DrawerClose>(id, o);
}
std::unique_ptr<ScriptedPolicy> MakeDrawerClosePolicy() {
  return std::make_unique<DrawerClosePolicy>();
}

}  // namespace mtq::tasks::internal
