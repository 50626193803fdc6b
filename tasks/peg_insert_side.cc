// peg-insert-side (Meta-World sawyer_peg_insertion_side_v2): pick the peg up
// and push its head into the block's hole from the side. The goal is the
// target for the head, 6.6 cm inside the hole: block + (0.03, 0, 0.13).
// Success: |(head - goal) * (1, 2, 2)| <= 0.07.
#include <cmath>

#include "tasks/policy_util.h"
#include "tasks/registry.h"
#include "tasks/reward.h"

namespace mtq::tasks::internal {
namespace {

using namespace reward;
using policy::Dist;
using policy::DistXY;

constexpr Vec3 kTargetInBlock = {0.03, 0, 0.13};
// The head (site pegHead) seen from the observed grasp site (pegGrasp).
constexpr Vec3 kHeadFromGrasp = {-0.13, 0, -0.01};

TaskSpec Spec() {
  TaskSpec s;
  s.name = "peg-insert-side";
  s.scene = "peg_insert.xml";
  s.hand_init = {0, 0.6, 0.2};
  s.object_range = {{0.0, 0.5, 0.02}, {0.2, 0.7, 0.02}};
  s.free_goal = true;
  // Meta-World's block range (-0.35, 0.4, 0)..(-0.25, 0.7, 0) + the target offset
  s.goal_range = {{-0.32, 0.4, 0.129}, {-0.22, 0.7, 0.131}};
  s.min_goal_dist_xy = 0.1;
  s.object_region = {{-0.1, 0.45, 0.02}, {0.35, 0.85, 0.02}};
  s.goal_region = {{-0.45, 0.4, 0.129}, {-0.1, 0.8, 0.131}};
  s.object_body = "peg";
  s.object_site = "pegGrasp";
  return s;
}

Vec3 Scaled(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], 2 * (a[1] - b[1]), 2 * (a[2] - b[2])};
}
double Norm(const Vec3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

// Meta-World's rect_prism_tolerance: 1 outside the box spanned by `zero` and
// `one`; inside, the product of the per-axis fractions from zero to one.
double RectPrism(const Vec3& p, const Vec3& zero, const Vec3& one) {
  double product = 1;
  for (int i = 0; i < 3; ++i) {
    const double lo = std::min(zero[i], one[i]), hi = std::max(zero[i], one[i]);
    if (p[i] < lo || p[i] > hi) return 1;
    product *= (p[i] - zero[i]) / (one[i] - zero[i]);
  }
  return product;
}

class PegInsertSide : public Task {
 public:
  PegInsertSide(int id, const TaskOptions& o)
      : Task(id, Spec(), o),
        peg_qpos_(JointQposAdr("pegjoint")),
        block_(BodyId("box")),
        head_(SiteId("pegHead")) {}

 protected:
  // the peg lies beside the block, its far end 2 cm clear of the block's face
  bool LayoutFits(const Layout& l) const override { return l.object[0] - l.goal[0] >= 0.21; }

  void Place(const Layout& l) override {
    mjtNum* q = data_->qpos + peg_qpos_;
    q[0] = l.object[0], q[1] = l.object[1], q[2] = l.object[2];
    q[3] = 1, q[4] = q[5] = q[6] = 0;
    for (int i = 0; i < 3; ++i) model_->body_pos[3 * block_ + i] = l.goal[i] - kTargetInBlock[i];
  }

  void OnReset() override { head_init_ = SitePos(head_); }

  double Reward(const Action& a, bool* success) override {
    const Vec3 head = SitePos(head_);
    const double obj_to_target = Norm(Scaled(head, goal_));
    double in_place = Tolerance(obj_to_target, 0, 0.07, Norm(Scaled(head_init_, goal_)));
    // the head in front of the block's face, below or above the hole
    const Vec3 b = {goal_[0] - kTargetInBlock[0], goal_[1], goal_[2] - kTargetInBlock[2]};
    const double below = RectPrism(head, {b[0] + 0.11, b[1] + 0.1, b[2] + 0.01},
                                   {b[0] + 0.15, b[1] - 0.1, b[2] + 0.096});
    const double above = RectPrism(head, {b[0] + 0.11, b[1] + 0.1, b[2] + 0.16},
                                   {b[0] + 0.17, b[1] - 0.1, b[2] + 0.19});
    in_place = Hamacher(in_place, Hamacher(above, below));

    // _gripper_caging_reward(obj_radius 0.0075, pad threshold 0.03, high density)
    auto pad_caging = [&](const Vec3& pad) {
      const double margin = std::abs(std::abs(pad[1] - obj_init_[1]) - 0.03);
      return Tolerance(std::abs(pad[1] - obj_[1]), 0.0075, 0.03, margin);
    };
    const double y_caging = Hamacher(pad_caging(LeftPad()), pad_caging(RightPad()));
    double grasped = CagedGrasp(y_caging, a[3]);
    const bool lifted =
        Dist(obj_, tcp_) < 0.08 && GripperOpening() > 0 && obj_[2] - 0.01 > obj_init_[2];
    if (lifted) grasped = 1;
    double r = Hamacher(grasped, in_place);
    if (lifted) r += 1 + 5 * in_place;
    *success = obj_to_target <= 0.07;
    if (*success) r = 10;
    return r;
  }

 private:
  int peg_qpos_, block_, head_;
  Vec3 head_init_{};
};

// Over the peg's grasp point, down open to its axis, close; then carry the
// head to 12 cm in front of the target, lined up with the hole, and push it in
// 3 cm past the target.
class PegInsertSidePolicy : public ScriptedPolicy {
 public:
  Action Act(const Observation& o) override {
    const auto p = policy::Parse(o);
    const Vec3 grasp = policy::Add(p.obj, 0, 0, -0.01);  // on the peg's axis
    if (Dist(p.hand, grasp) >= 0.02) {
      if (DistXY(p.hand, grasp) > 0.012) {
        return policy::Move(p.hand, policy::Add(grasp, 0, 0, 0.1), 25, -1);
      }
      return policy::Move(p.hand, grasp, 25, -1);
    }
    if (p.grip > kClosedOnPeg) return policy::Move(p.hand, grasp, 25, 1);  // wait for the fingers
    const Vec3 head = policy::Add(p.obj, kHeadFromGrasp[0], kHeadFromGrasp[1], kHeadFromGrasp[2]);
    const bool lined_up =
        std::abs(head[1] - p.goal[1]) < 0.01 && std::abs(head[2] - p.goal[2]) < 0.01;
    const Vec3 to = lined_up ? policy::Add(p.goal, -0.03, 0, 0) : policy::Add(p.goal, 0.12, 0, 0);
    // move the hand by the head's error: the two move together in the grasp
    return policy::Move(head, to, 25, 1);
  }

 private:
  static constexpr double kClosedOnPeg = 0.45;  // gripper opening once the pads hold the 3 cm peg
};

}  // namespace

std::unique_ptr<Task> MakePegInsertSide(int id, const TaskOptions& o) {
  return Create<PegInsertSide>(id, o);
}
std::unique_ptr<ScriptedPolicy> MakePegInsertSidePolicy() {
  return std::make_unique<PegInsertSidePolicy>();
}

}  // namespace mtq::tasks::internal
