// window-open and window-close (Meta-World sawyer_window_open_v2 and
// sawyer_window_close_v2): one sash on a slide, pushed by its handle along +x
// (open: from closed, by 0.2) or -x (close: from open by 0.2, back to the
// base). Success: |handle_x - target_x| <= 0.05. The two share the scene, the
// task class and the expert; what differs is in WindowVariant.
#include "tasks/policy_util.h"
#include "tasks/registry.h"
#include "tasks/reward.h"

namespace mtq::tasks::internal {
namespace {

using namespace reward;
using policy::Dist;

struct WindowVariant {
  const char* name;
  bool open;         // push along +x from closed, else along -x from open
  Box object_range;  // Meta-World's range of the window base
  Box object_region;
  const char* handle_site;  // the TCP spot the expert pushes from
  // The expert: the x band (hand - handle) in which it pushes, and how far
  // past the goal it aims.
  double push_dx_lo, push_dx_hi, push_past;
};

const WindowVariant kOpen{"window-open",
                          true,
                          {{-0.1, 0.7, 0.16}, {0.1, 0.9, 0.16}},
                          {{-0.4, 0.6, 0.16}, {0.2, 1.0, 0.16}},
                          "handleOpenStart",
                          -0.02,
                          0.03,
                          0.005};
const WindowVariant kClose{"window-close",
                           false,
                           {{0, 0.75, 0.2}, {0, 0.9, 0.2}},
                           {{-0.4, 0.6, 0.2}, {0.2, 1.0, 0.2}},
                           "handleCloseStart",
                           -0.03,
                           0.02,
                           0.01};

TaskSpec Spec(const WindowVariant& v) {
  TaskSpec s;
  s.name = v.name;
  s.scene = "window.xml";
  s.hand_init = {0, 0.4, 0.2};
  s.object_range = v.object_range;
  s.object_region = v.object_region;
  s.object_body = "sash";
  s.object_site = v.handle_site;
  return s;
}

class Window : public Task {
 public:
  Window(int id, const TaskOptions& o, const WindowVariant& v)
      : Task(id, Spec(v), o),
        open_(v.open),
        window_(BodyId("window")),
        slide_(JointQposAdr("window_slide")) {}

 protected:
  Vec3 GoalFor(const Layout& l) const override {
    if (!open_) return l.object;
    return {l.object[0] + 0.2, l.object[1], l.object[2]};
  }

  void Place(const Layout& l) override {
    for (int i = 0; i < 3; ++i) model_->body_pos[3 * window_ + i] = l.object[i];
    data_->qpos[slide_] = open_ ? 0 : 0.2;
  }

  double Reward(const Action&, bool* success) override {
    const double target_to_obj = std::abs(obj_[0] - goal_[0]);
    const double init_margin = std::abs(Dist(obj_init_, tcp_init_) - 0.02);
    double in_place, reach;
    if (open_) {
      const double target_to_obj_init = std::abs(layout_.object[0] - goal_[0]);  // 0.2
      in_place = Tolerance(target_to_obj, 0, 0.05, std::abs(target_to_obj_init - 0.05));
      reach = Tolerance(Dist(obj_, tcp_), 0, 0.02, init_margin);
    } else {
      in_place = Tolerance(target_to_obj, 0, 0.05, 0.15);
      reach = Tolerance(Dist(obj_, tcp_), 0, 0.02, init_margin, Sigmoid::kGaussian);
    }
    *success = target_to_obj <= 0.05;
    return 10 * Hamacher(reach, in_place);
  }

 private:
  bool open_;
  int window_, slide_;
};

template <const WindowVariant& kVariant>
class WindowTask : public Window {
 public:
  WindowTask(int id, const TaskOptions& o) : Window(id, o, kVariant) {}
};

// Line up in front of the handle, move in beside it, push along x.
class WindowPolicy : public ScriptedPolicy {
 public:
  explicit WindowPolicy(const WindowVariant& v) : v_(v) {}
  Action Act(const Observation& o) override {
    const auto p = policy::Parse(o);
    const Vec3& a = p.obj;  // TCP spot: on the handle point, beside the plate
    const double dx = p.hand[0] - a[0], dy = p.hand[1] - a[1], dz = p.hand[2] - a[2];
    const Vec3 front = policy::Add(a, 0, -0.08, 0);
    if (std::abs(dy) <= 0.015 && std::abs(dz) < 0.02 && dx > v_.push_dx_lo && dx < v_.push_dx_hi) {
      return policy::Move(p.hand, {p.goal[0] + v_.push_past, a[1], a[2]}, 25, 1);  // push
    }
    if (dy < -0.015 && std::abs(dx) < 0.005 && std::abs(dz) < 0.01) {
      return policy::Move(p.hand, a, 25, 1);  // move in
    }
    return policy::Move(p.hand, front, 25, 1);  // line up
  }

 private:
  const WindowVariant& v_;
};

}  // namespace

std::unique_ptr<Task> MakeWindowOpen(int id, const TaskOptions& o) {
  return Create<WindowTask<kOpen>>(id, o);
}
std::unique_ptr<ScriptedPolicy> MakeWindowOpenPolicy() {
  return std::make_unique<WindowPolicy>(kOpen);
}
std::unique_ptr<Task> MakeWindowClose(int id, const TaskOptions& o) {
  return Create<WindowTask<kClose>>(id, o);
}
std::unique_ptr<ScriptedPolicy> MakeWindowClosePolicy() {
  return std::make_unique<WindowPolicy>(kClose);
}

}  // namespace mtq::tasks::internal
