// Tanh-squashed diagonal Gaussian policy head with the log-prob correction.
// Input: the actor MLP's output, 2A x B: rows [0, A) mean, rows [A, 2A) log-std
// (clamped to [kLogStdMin, kLogStdMax], zero gradient outside). With eps ~ N(0, I):
//   u = mu + exp(ls) * eps,  a = tanh(u),
//   log pi(a) = sum_j [-eps_j^2/2 - ls_j - log(2 pi)/2 - 2 (log 2 - u_j - softplus(-2 u_j))].
#ifndef MTQ_CORE_NN_TANH_GAUSSIAN_H_
#define MTQ_CORE_NN_TANH_GAUSSIAN_H_

#include "core/nn/mlp.h"

namespace mtq::nn {

class TanhGaussianHead {
 public:
  static constexpr float kLogStdMin = -20.0f;
  static constexpr float kLogStdMax = 2.0f;

  explicit TanhGaussianHead(int act_dim = 4) : act_dim_(act_dim) {}
  int act_dim() const { return act_dim_; }

  // Reparameterised sample; keeps what Backward needs.
  void Forward(const MatRef& out, const MatRef& eps);
  const Mat& action() const { return a_; }          // A x B
  const RowVec& log_prob() const { return logp_; }  // 1 x B
  // Gradient of (sum_ij d_action_ij a_ij + sum_i d_logp_i logp_i) w.r.t. out.
  void Backward(const MatRef& d_action, const RowVec& d_logp, Mat* d_out) const;

  // tanh(mu) into a (A x B).
  static void Deterministic(const MatRef& out, int act_dim, Mat* a);

 private:
  int act_dim_;
  Mat u_, std_, eps_, a_, ls_mask_;
  RowVec logp_;
};

}  // namespace mtq::nn

#endif  // MTQ_CORE_NN_TANH_GAUSSIAN_H_
