// reach (Meta-World sawyer_reach_v2): move the TCP to a goal in the air.
// Success: |tcp - goal| <= 0.05.
#include "tasks/policy_util.h"
#include "tasks/puck_task.h"
#include "tasks/registry.h"
#include "tasks/reward.h"

namespace mtq::tasks::internal {
namespace {

using namespace reward;
using policy::Dist;

TaskSpec Spec() {
  TaskSpec s = PuckSpec("reach");
  s.goal_range = {{-0.1, 0.8, 0.05}, {0.1, 0.9, 0.3}};
  s.goal_in_3d = true;
  s.goal_region = {{-0.45, 0.45, 0.05}, {0.45, 0.95, 0.4}};
  return s;
}

class Reach : public PuckTask {
 public:
  Reach(int id, const TaskOptions& o) : PuckTask(id, Spec(), o) {}

 protected:
  double Reward(const Action&, bool* success) override {
    const double d = Dist(tcp_, goal_);
    *success = d <= 0.05;
    return 10 * Tolerance(d, 0, 0.05, Dist(spec().hand_init, goal_));
  }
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
