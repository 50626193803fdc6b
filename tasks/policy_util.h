// Helpers for the scripted experts: observation fields and the
// proportional move of Meta-World's policies, clip(p * (to - from), -1, 1).
#ifndef MTQ_TASKS_POLICY_UTIL_H_
#define MTQ_TASKS_POLICY_UTIL_H_

#include <algorithm>
#include <cmath>

#include "tasks/task.h"

namespace mtq::tasks::policy {

struct Parsed {
  Vec3 hand;    // TCP, obs[0:3]
  double grip;  // gripper opening, obs[3]
  Vec3 obj;     // obs[4:7]
  Vec3 goal;    // obs[36:39]
};

inline Parsed Parse(const Observation& o) {
  return {{o[0], o[1], o[2]},
          o[3],
          {o[4], o[5], o[6]},
          {o[kGoalBegin], o[kGoalBegin + 1], o[kGoalBegin + 2]}};
}

inline Vec3 Add(const Vec3& a, double x, double y, double z) {
  return {a[0] + x, a[1] + y, a[2] + z};
}

inline double DistXY(const Vec3& a, const Vec3& b) { return std::hypot(a[0] - b[0], a[1] - b[1]); }

inline double Dist(const Vec3& a, const Vec3& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

inline Action Move(const Vec3& from, const Vec3& to, double p, double grip) {
  Action a;
  for (int i = 0; i < 3; ++i) {
    a[i] = static_cast<float>(std::clamp(p * (to[i] - from[i]), -1.0, 1.0));
  }
  a[3] = static_cast<float>(std::clamp(grip, -1.0, 1.0));
  return a;
}

}  // namespace mtq::tasks::policy

#endif  // MTQ_TASKS_POLICY_UTIL_H_
