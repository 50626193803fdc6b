#include "rl/qwale.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "core/nn/random.h"
#include "core/nn/serialize.h"

namespace mtq::rl {

float DiscriminatorReward(float d) { return -std::log(1.f - d + 1e-10f); }

float DiscriminatorRewardFromLogit(float z) {
  const float one_minus_d = 1.f / (1.f + std::exp(z));  // sigmoid(-z)
  return -std::log(one_minus_d + 1e-10f);
}

QNormaliser QNormaliser::Fit(const float* q, size_t n) {
  QNormaliser qn;
  if (n == 0) return qn;
  qn.lo = *std::min_element(q, q + n);
  qn.hi = *std::max_element(q, q + n);
  return qn;
}

TaskQNormaliser TaskQNormaliser::Fit(const float* raw_q, const int32_t* task, size_t n) {
  TaskQNormaliser t;
  t.all_ = QNormaliser::Fit(raw_q, n);
  for (size_t i = 0; i < n; ++i) {
    auto [it, fresh] = t.per_task_.try_emplace(task[i], QNormaliser{raw_q[i], raw_q[i]});
    if (!fresh) {
      it->second.lo = std::min(it->second.lo, raw_q[i]);
      it->second.hi = std::max(it->second.hi, raw_q[i]);
    }
  }
  return t;
}

const QNormaliser& TaskQNormaliser::Of(int32_t task) const {
  const auto it = per_task_.find(task);
  return it == per_task_.end() ? all_ : it->second;
}

void TaskQNormaliser::Apply(Batch* prior) const {
  for (int i = 0; i < prior->size; ++i)
    prior->prior_q[i] = (*this)(prior->task[i], prior->prior_q[i]);
}

void DenormaliseQ(float lo, float hi, std::vector<float>* q) {
  for (float& x : *q) x = x * (hi - lo) + lo;
}

std::vector<float> PriorRawQ(const Batch& prior, const MtSac& frozen, bool masked, float lo,
                             float hi) {
  std::vector<float> q;
  if (masked) {
    // In slices: the whole prior at once would hold its activations (about
    // 200 MB for the shipped one) at the same time.
    constexpr int kSlice = 4096;
    q.reserve(prior.size);
    std::vector<float> part;
    std::vector<int64_t> idx;
    for (int64_t at = 0; at < prior.size; at += kSlice) {
      idx.clear();
      for (int64_t i = at; i < std::min<int64_t>(prior.size, at + kSlice); ++i) idx.push_back(i);
      frozen.CriticQ1(Subset(prior, idx), &part);
      q.insert(q.end(), part.begin(), part.end());
    }
  } else {
    if (prior.prior_q.size() != static_cast<size_t>(prior.size))
      throw std::invalid_argument("PriorRawQ: the prior has no prior_q column");
    q = prior.prior_q;
    DenormaliseQ(lo, hi, &q);
  }
  return q;
}

EnvReward EnvRewardOf(config::SingleLifeConfig::Method m, const config::SingleLifeConfig& sl) {
  if (m == config::SingleLifeConfig::MT_QWALE_ENV_REWARD) return EnvReward::kOutsideScale;
  return sl.add_env_reward() ? EnvReward::kInsideScale : EnvReward::kNone;
}

config::SacConfig SacConfigForRelabelledRewards(config::SacConfig sac) {
  sac.set_reward_scale(1);
  return sac;
}

float TaskWeight(int32_t task, int life_task, float off_task_weight) {
  return life_task < 0 || task == life_task ? 1.f : off_task_weight;
}

void PriorWeights(const float* q, const int32_t* task, int n, float baseline, int life_task,
                  float off_task_weight, float* out) {
  for (int i = 0; i < n; ++i) {
    const float tw = TaskWeight(task[i], life_task, off_task_weight);
    out[i] = tw * std::exp(q[i] - baseline);
  }
}

std::vector<float> PriorWeights(const float* q, const int32_t* task, int n, float baseline,
                                int life_task, float off_task_weight) {
  std::vector<float> w(n);
  PriorWeights(q, task, n, baseline, life_task, off_task_weight, w.data());
  return w;
}

float WeightedBceWithLogits(int n, const float* z, const float* y, const float* w, float* dz) {
  double loss = 0;
  for (int i = 0; i < n; ++i) {
    const float zi = z[i];
    loss += w[i] * (std::max(zi, 0.f) - zi * y[i] + std::log1p(std::exp(-std::fabs(zi))));
    if (dz) {
      const float s = 1.f / (1.f + std::exp(-zi));
      dz[i] = w[i] * (s - y[i]) / n;
    }
  }
  return static_cast<float>(loss / n);
}

Discriminator::Discriminator(const mtq::config::DiscriminatorConfig& cfg, uint64_t seed)
    : cfg_(cfg), rng_(seed) {
  std::vector<int> sizes{kObsDim + (cfg.state_action() ? kActDim : 0)};
  for (uint32_t l = 0; l < cfg.layers(); ++l) sizes.push_back(static_cast<int>(cfg.hidden()));
  sizes.push_back(1);
  mlp_ = nn::MLP(sizes);
  mlp_.XavierInit(rng_);
  adam_ = nn::Adam({static_cast<size_t>(mlp_.params().size())}, cfg.lr());
}

void Discriminator::FillInput(const Batch& b, nn::Mat* x, int col0) const {
  x->middleCols(col0, b.size).topRows(kObsDim) = nn::CMatMap(b.obs.data(), kObsDim, b.size);
  if (cfg_.state_action())
    x->middleCols(col0, b.size).bottomRows(kActDim) = nn::CMatMap(b.action.data(), kActDim, b.size);
}

float Discriminator::LossAndGrad(const nn::MatRef& x, const float* y, const float* w, bool grads) {
  const int n = static_cast<int>(x.cols());
  const nn::Mat& z = mlp_.Forward(x);
  dz_.resize(1, n);
  const float loss = WeightedBceWithLogits(n, z.data(), y, w, grads ? dz_.data() : nullptr);
  if (grads) {
    mlp_.Backward(dz_, true);  // sets the gradients
  }
  return loss;
}

float Discriminator::Update(const Batch& prior, const Batch& online, float baseline,
                            int life_task) {
  const int np = prior.size, no = online.size, n = np + no;
  if (n == 0) return 0.f;
  x_.resize(in_dim(), n);
  FillInput(prior, &x_, 0);
  FillInput(online, &x_, np);
  y_.assign(n, 0.f);
  w_.assign(n, 1.f);
  std::fill(y_.begin(), y_.begin() + np, 1.f);
  if (!prior.prior_q.empty()) {
    if (static_cast<int>(prior.prior_q.size()) != np)
      throw std::invalid_argument("Discriminator: prior_q size != prior size");
    PriorWeights(prior.prior_q.data(), prior.task.data(), np, baseline, life_task,
                 cfg_.off_task_weight(), w_.data());
  } else {
    for (int i = 0; i < np; ++i)
      w_[i] = TaskWeight(prior.task[i], life_task, cfg_.off_task_weight());
  }
  float loss;
  if (!cfg_.mixup()) {
    loss = LossAndGrad(x_, y_.data(), w_.data(), true);
  } else {
    // mixup: lambda_i ~ Beta(1, 1) = U(0, 1), partner perm_[i] (a random permutation).
    perm_.resize(n);
    std::iota(perm_.begin(), perm_.end(), 0);
    std::shuffle(perm_.begin(), perm_.end(), rng_);
    xm_.resize(in_dim(), n);
    ym_.resize(n);
    wm_.resize(n);
    for (int i = 0; i < n; ++i) {
      const float lam = nn::Uniform01(rng_);
      const int j = perm_[i];
      xm_.col(i) = lam * x_.col(i) + (1.f - lam) * x_.col(j);
      ym_[i] = lam * y_[i] + (1.f - lam) * y_[j];
      wm_[i] = lam * w_[i] + (1.f - lam) * w_[j];
    }
    loss = LossAndGrad(xm_, ym_.data(), wm_.data(), true);
  }
  adam_.Step(&mlp_.params(), mlp_.grads());
  return loss;
}

void Discriminator::Predict(const Batch& b, std::vector<float>* d) const {
  px_.resize(in_dim(), b.size);
  FillInput(b, &px_, 0);
  mlp_.Predict(px_, &pout_, &psa_, &psb_);
  d->resize(b.size);
  for (int i = 0; i < b.size; ++i) (*d)[i] = 1.f / (1.f + std::exp(-pout_(0, i)));
}

void Discriminator::RelabelRewards(Batch* b, float reward_scale, EnvReward env) const {
  px_.resize(in_dim(), b->size);
  FillInput(*b, &px_, 0);
  mlp_.Predict(px_, &pout_, &psa_, &psb_);
  for (int i = 0; i < b->size; ++i) {
    const float d = DiscriminatorRewardFromLogit(pout_(0, i));
    switch (env) {
      case EnvReward::kNone:
        b->reward[i] = reward_scale * d;
        break;
      case EnvReward::kInsideScale:
        b->reward[i] = reward_scale * (d + b->reward[i]);
        break;
      case EnvReward::kOutsideScale:
        b->reward[i] = reward_scale * d + b->reward[i];
        break;
    }
  }
}

nn::NetParams Discriminator::Export() const {
  nn::NetParams p;
  p.set_kind("discriminator");
  mlp_.Save(&p, "");
  (*p.mutable_meta())["state_action"] = cfg_.state_action() ? "1" : "0";
  return p;
}

void Discriminator::Import(const nn::NetParams& p) { mlp_.Load(p, ""); }

}  // namespace mtq::rl
