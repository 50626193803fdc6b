// What pick-place, push and reach share: the puck scene (a free cylinder and a
// free goal), its Meta-World object range and feasible region, and placing the
// puck upright at the layout's position. Internal to the task files.
#ifndef MTQ_TASKS_PUCK_TASK_H_
#define MTQ_TASKS_PUCK_TASK_H_

#include <cmath>
#include <optional>

#include "tasks/policy_util.h"
#include "tasks/reward.h"
#include "tasks/task.h"

namespace mtq::tasks::internal {

// The puck experts' grasp, Meta-World's: above the puck (8 cm) until aligned
// within 1.2 cm in x-y, down onto it with the gripper open, then close and
// wait for the fingers; nullopt once they have closed on it (the expert's
// own move follows).
inline std::optional<Action> GraspPuck(const policy::Parsed& p) {
  if (policy::Dist(p.hand, p.obj) >= 0.02) {
    if (policy::DistXY(p.hand, p.obj) > 0.012) {
      return policy::Move(p.hand, policy::Add(p.obj, 0, 0, 0.08), 25, -1);
    }
    return policy::Move(p.hand, p.obj, 25, -1);
  }
  if (p.grip > 0.5) return policy::Move(p.hand, p.obj, 25, 1);  // wait for the fingers
  return std::nullopt;
}

// The puck tasks' common spec; each task adds its goal range and region.
inline TaskSpec PuckSpec(const char* name) {
  TaskSpec s;
  s.name = name;
  s.scene = "puck.xml";
  s.hand_init = {0, 0.6, 0.2};
  s.object_range = {{-0.1, 0.6, 0.02}, {0.1, 0.7, 0.02}};
  s.free_goal = true;
  s.min_goal_dist_xy = 0.15;
  s.object_region = {{-0.4, 0.45, 0.02}, {0.4, 0.9, 0.02}};
  s.object_body = "obj";
  return s;
}

class PuckTask : public Task {
 protected:
  PuckTask(int id, TaskSpec spec, const TaskOptions& o)
      : Task(id, std::move(spec), o), obj_qpos_(JointQposAdr("objjoint")) {}

  void Place(const Layout& l) override {
    mjtNum* q = data_->qpos + obj_qpos_;
    q[0] = l.object[0], q[1] = l.object[1], q[2] = l.object[2];
    q[3] = 1, q[4] = q[5] = q[6] = 0;
  }

 private:
  int obj_qpos_;
};

}  // namespace mtq::tasks::internal

#endif  // MTQ_TASKS_PUCK_TASK_H_
