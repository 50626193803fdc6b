// Adam, gradient-norm clipping and Polyak averaging over flat parameter vectors.
#ifndef MTQ_CORE_NN_OPTIM_H_
#define MTQ_CORE_NN_OPTIM_H_

#include <cstdint>
#include <initializer_list>
#include <vector>

#include "core/nn/mlp.h"
#include "idl/nn.pb.h"

namespace mtq::nn {

struct ParamGrad {
  Vec* param;
  const Vec* grad;
};

// Adam as in PyTorch (bias-corrected, eps outside the sqrt), one step counter
// shared by all parameter groups; group i's moments match the i-th ParamGrad.
class Adam {
 public:
  Adam() = default;
  Adam(std::vector<size_t> group_sizes, float lr, float beta1 = 0.9f, float beta2 = 0.999f,
       float eps = 1e-8f);
  void Step(std::initializer_list<ParamGrad> groups);
  void Step(Vec* param, const Vec& grad) { Step({ParamGrad{param, &grad}}); }
  int64_t step() const { return step_; }
  float lr() const { return lr_; }
  void set_lr(float lr) { lr_ = lr; }
  void Save(AdamState* s) const;
  void Load(const AdamState& s);  // throws std::runtime_error on a size mismatch

 private:
  float lr_ = 3e-4f, beta1_ = 0.9f, beta2_ = 0.999f, eps_ = 1e-8f;
  int64_t step_ = 0;
  std::vector<Vec> m_, v_;
};

// Scales all gradients by max_norm / (norm + 1e-6) when their joint L2 norm
// exceeds max_norm (max_norm <= 0: off). Returns the norm before clipping.
float ClipGradNorm(std::initializer_list<Vec*> grads, float max_norm);
// The parts of ClipGradNorm, for gradients summed on several threads: the
// squared L2 norm (accumulated in double), and the factor max_norm /
// (norm + 1e-6) for a joint squared norm above max_norm^2, else 1.
double SquaredNorm(std::initializer_list<const Vec*> grads);
float ClipScale(double squared_norm, float max_norm);

// target = (1 - tau) * target + tau * source
void Polyak(const Vec& source, Vec* target, float tau);

}  // namespace mtq::nn

#endif  // MTQ_CORE_NN_OPTIM_H_
