// reach (Meta-World sawyer_reach_v2): move the TCP to a goal in the air.
// Success: |tcp - goal| <= 0.05.
#include "tasks/policy_util.h"
#include "tasks/registry.h"
#include "tasks/reward.h"

namespace mtq::tasks::internal {
namespace {

using namespace reward;
using policy::Dist;

TaskSpec Spec() {
  TaskSpec s;
  s.name = "reach";
  s.scene = "puck.xml";
  s.hand_init = {0, 0.6, 0.2};
  s.object_range = {{-0.1, 0.6, 0.02}, {0.1, 0.7, 0.02}};
  s.free_goal = true;
  s.goal_range = {{-0.1, 0.8, 0.05}, {0.1, 0.9, 0.3}};
  s.goal_in_3d = true;
  s.min_goal_dist_xy = 0.15;
  s.object_region = {{-0.4, 0.45, 0.02}, {0.4, 0.9, 0.02}};
  s.goal_region = {{-0.45, 0.45, 0.05}, {0.45, 0.95, 0.4}};
  s.object_body = "obj";
  return s;
}

class Reach : public Task {
 public:
  Reach(int id, const TaskOptions& o) : Task(id, Spec(), o), obj_qpos_(JointQposAdr("objjoint")) {}

 protected:
  void Place(const Layout& l) override {
    mjtNum* q = data_->qpos + obj_qpos_;
    q[0] = l.object[0], q[1] = l.object[1], q[2] = l.object[2];
    q[3] = 1, q[4] = q[5] = q[6] = 0;
  }

  double Reward(const Action&, bool* success) override {
    const double d = Dist(tcp_, goal_);
    *success = d <= 0.05;
    return 10 * Tolerance(d, 0, 0.05, Dist(spec().hand_init, goal_));
  }

 private:
  int obj_qpos_;
};

class ReachPolicy : public ScriptedPolicy {
 public:
  Action Act(const Observation& o) override {
    const auto p = policy::Parse(o);
    return policy::Move(p.hand, p.goal, 25, 0);
  }
};

}  // namespace

std::unique_ptr<Task> MakeReach(int id, const TaskOptions& o) { return Create<Reach>(id, o); }
std::unique_ptr<ScriptedPolicy> MakeReachPolicy() { return std::make_unique<ReachPolicy>(); }

}  // namespace mtq::tasks::internal
