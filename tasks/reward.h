// Meta-World v2 reward helpers (metaworld/envs/mujoco/utils/reward_utils.py):
// tolerance with gaussian / long_tail sigmoids and the hamacher product.
#ifndef MTQ_TASKS_REWARD_H_
#define MTQ_TASKS_REWARD_H_

#include <cmath>

namespace mtq::tasks::reward {

enum class Sigmoid { kGaussian, kLongTail };

// 1 inside [lo, hi]; outside it decays with the distance d to the nearest
// bound, in units of margin, to value_at_margin at d = 1:
//   gaussian:  v^(d^2)
//   long_tail: 1 / (1 + d^2 (1/v - 1))
// margin <= 0 gives a step (Meta-World raises on a negative margin).
inline double Tolerance(double x, double lo, double hi, double margin,
                        Sigmoid sigmoid = Sigmoid::kLongTail, double value_at_margin = 0.1) {
  if (lo <= x && x <= hi) return 1.0;
  if (!(margin > 0)) return 0.0;
  const double d = (x < lo ? lo - x : x - hi) / margin;
  if (sigmoid == Sigmoid::kGaussian) {
    return std::exp(std::log(value_at_margin) * d * d);
  }
  return 1.0 / (1.0 + d * d * (1.0 / value_at_margin - 1.0));
}

// Hamacher t-norm of a, b in [0, 1]: a b / (a + b - a b), 0 when both are 0.
inline double Hamacher(double a, double b) {
  const double denom = a + b - a * b;
  return denom > 0 ? a * b / denom : 0.0;
}

inline double Clip(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

}  // namespace mtq::tasks::reward

#endif  // MTQ_TASKS_REWARD_H_
