#include "core/nn/optim.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/nn/serialize.h"

namespace mtq::nn {

Adam::Adam(std::vector<size_t> group_sizes, float lr, float beta1, float beta2, float eps)
    : lr_(lr), beta1_(beta1), beta2_(beta2), eps_(eps) {
  for (size_t n : group_sizes) {
    m_.push_back(Vec::Zero(n));
    v_.push_back(Vec::Zero(n));
  }
}

void Adam::Step(std::initializer_list<ParamGrad> groups) {
  if (groups.size() != m_.size()) throw std::invalid_argument("Adam: group count mismatch");
  ++step_;
  const double bc1 = 1.0 - std::pow(static_cast<double>(beta1_), static_cast<double>(step_));
  const double bc2 = 1.0 - std::pow(static_cast<double>(beta2_), static_cast<double>(step_));
  const float step_size = static_cast<float>(lr_ / bc1);
  const float inv_sqrt_bc2 = static_cast<float>(1.0 / std::sqrt(bc2));
  const float b1 = beta1_, b2 = beta2_, eps = eps_;
  size_t gi = 0;
  for (const ParamGrad& pg : groups) {
    Vec& m = m_[gi];
    Vec& v = v_[gi];
    ++gi;
    // Blocks of 2048 keep m, v, p and g of a block in L1 across the three
    // (vectorised) statements: one trip through memory instead of three.
    const Eigen::Index n = m.size();
    constexpr Eigen::Index kBlock = 2048;
    for (Eigen::Index i0 = 0; i0 < n; i0 += kBlock) {
      const Eigen::Index len = std::min(kBlock, n - i0);
      auto p = pg.param->segment(i0, len).array();
      auto g = pg.grad->segment(i0, len).array();
      auto ma = m.segment(i0, len).array();
      auto va = v.segment(i0, len).array();
      ma = b1 * ma + (1.f - b1) * g;
      va = b2 * va + (1.f - b2) * g.square();
      p -= step_size * ma / (va.sqrt() * inv_sqrt_bc2 + eps);
    }
  }
}

void Adam::Save(AdamState* s) const {
  s->set_step(step_);
  s->clear_m();
  s->clear_v();
  for (size_t i = 0; i < m_.size(); ++i) {
    PutTensor(s->add_m(), "m" + std::to_string(i), {static_cast<int>(m_[i].size())}, m_[i].data());
    PutTensor(s->add_v(), "v" + std::to_string(i), {static_cast<int>(v_[i].size())}, v_[i].data());
  }
}

void Adam::Load(const AdamState& s) {
  if (static_cast<size_t>(s.m_size()) != m_.size() || static_cast<size_t>(s.v_size()) != v_.size())
    throw std::runtime_error("AdamState: group count mismatch");
  step_ = s.step();
  for (size_t i = 0; i < m_.size(); ++i) {
    GetTensor(s.m(static_cast<int>(i)), m_[i].size(), m_[i].data());
    GetTensor(s.v(static_cast<int>(i)), v_[i].size(), v_[i].data());
  }
}

double SquaredNorm(std::initializer_list<const Vec*> grads) {
  double sq = 0;
  for (const Vec* g : grads) sq += static_cast<double>(g->squaredNorm());
  return sq;
}

float ClipScale(double squared_norm, float max_norm) {
  const float norm = static_cast<float>(std::sqrt(squared_norm));
  return max_norm > 0 && norm > max_norm ? max_norm / (norm + 1e-6f) : 1.f;
}

float ClipGradNorm(std::initializer_list<Vec*> grads, float max_norm) {
  double sq = 0;
  for (const Vec* g : grads) sq += static_cast<double>(g->squaredNorm());
  const float c = ClipScale(sq, max_norm);
  if (c != 1.f)
    for (Vec* g : grads) *g *= c;
  return static_cast<float>(std::sqrt(sq));
}

void Polyak(const Vec& source, Vec* target, float tau) {
  target->array() = (1.f - tau) * target->array() + tau * source.array();
}

}  // namespace mtq::nn
