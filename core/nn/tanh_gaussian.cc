#include "core/nn/tanh_gaussian.h"

#include <cmath>

namespace mtq::nn {

namespace {
inline float Softplus(float x) { return std::max(x, 0.f) + std::log1p(std::exp(-std::fabs(x))); }
constexpr float kHalfLog2Pi = 0.91893853320467274f;
constexpr float kLog2 = 0.69314718055994531f;
}  // namespace

void TanhGaussianHead::Forward(const MatRef& out, const MatRef& eps) {
  const int A = act_dim_;
  const Eigen::Index B = out.cols();
  u_.resize(A, B);
  std_.resize(A, B);
  eps_.resize(A, B);
  a_.resize(A, B);
  ls_mask_.resize(A, B);
  logp_.resize(B);
  eps_ = eps;
  for (Eigen::Index i = 0; i < B; ++i) {
    float lp = 0;
    for (int j = 0; j < A; ++j) {
      const float raw = out(A + j, i);
      const float ls = std::min(std::max(raw, kLogStdMin), kLogStdMax);
      ls_mask_(j, i) = (raw >= kLogStdMin && raw <= kLogStdMax) ? 1.f : 0.f;
      const float s = std::exp(ls);
      const float e = eps(j, i);
      const float u = out(j, i) + s * e;
      std_(j, i) = s;
      u_(j, i) = u;
      a_(j, i) = std::tanh(u);
      lp += -0.5f * e * e - ls - kHalfLog2Pi - 2.f * (kLog2 - u - Softplus(-2.f * u));
    }
    logp_(i) = lp;
  }
}

void TanhGaussianHead::Backward(const MatRef& d_action, const RowVec& d_logp, Mat* d_out) const {
  const int A = act_dim_;
  const Eigen::Index B = a_.cols();
  d_out->resize(2 * A, B);
  for (Eigen::Index i = 0; i < B; ++i) {
    const float dl = d_logp(i);
    for (int j = 0; j < A; ++j) {
      const float a = a_(j, i);
      // d a / d u = 1 - a^2;  d logp / d u = 2 tanh(u) = 2 a.
      const float gu = d_action(j, i) * (1.f - a * a) + dl * 2.f * a;
      (*d_out)(j, i) = gu;
      (*d_out)(A + j, i) = (gu * std_(j, i) * eps_(j, i) - dl) * ls_mask_(j, i);
    }
  }
}

void TanhGaussianHead::Deterministic(const MatRef& out, int act_dim, Mat* a) {
  *a = out.topRows(act_dim).array().tanh().matrix();
}

}  // namespace mtq::nn
