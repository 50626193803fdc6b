// QWALE discriminator and reward math (Chen et al. 2022; MT-QWALE weighting).
//   D(s) = sigmoid(MLP(s)), obs -> hidden x layers -> 1 (D(s, a) optional).
//   Loss: weighted binary cross-entropy on the logits (sigmoid applied once, in
//   the stable log-sum-exp form): prior samples label 1 with weight
//   task_weight * exp(q - b), online samples label 0 with weight 1; optional
//   mixup (lambda ~ Beta(1, 1) = U(0, 1) per sample, random permutation, mixing
//   inputs, labels and weights).
//   Reward: r(s) = -log(1 - D(s) + 1e-10).
#ifndef MTQ_RL_QWALE_H_
#define MTQ_RL_QWALE_H_

#include <cstdint>
#include <map>
#include <random>
#include <vector>

#include "core/batch.h"
#include "core/nn/mlp.h"
#include "core/nn/optim.h"
#include "rl/sac.h"
#include "idl/config.pb.h"
#include "idl/nn.pb.h"

namespace mtq::rl {

// -log(1 - d + 1e-10)
float DiscriminatorReward(float d);
// The same from the logit z (1 - sigmoid(z) = sigmoid(-z), no cancellation).
float DiscriminatorRewardFromLogit(float z);

// Min-max normalisation of the frozen prior critic's Q over the prior data:
// Fit on the prior Q values, then apply to prior Q's and to the baseline
// (the latest online transition's Q); the baseline is not clipped.
struct QNormaliser {
  float lo = 0, hi = 1;
  static QNormaliser Fit(const float* q, size_t n);
  float operator()(float q) const { return hi > lo ? (q - lo) / (hi - lo) : 0.f; }
};

// The frozen prior critic's Q normalised per task, as the official QWALE code
// normalises over the life task's own prior: each task's [min, max] of raw Q
// over its prior states. One range over all tasks (Q spans -866 to 1,768 in
// the shipped prior) left most tasks' weights within 1.07-1.13x of each other.
class TaskQNormaliser {
 public:
  // Per-task ranges of raw Q values; a task without samples falls back to
  // the range over all of them.
  static TaskQNormaliser Fit(const float* raw_q, const int32_t* task, size_t n);
  float operator()(int32_t task, float raw_q) const { return Of(task)(raw_q); }
  const QNormaliser& Of(int32_t task) const;
  // prior->prior_q (raw Q on entry) := each sample's Q in its own task's range.
  void Apply(mtq::Batch* prior) const;

 private:
  QNormaliser all_;
  std::map<int32_t, QNormaliser> per_task_;
};

// Raw Q from a prior_q column normalised with one range [lo, hi] (a prior
// file's, whose meta holds it): q * (hi - lo) + lo, in place.
void DenormaliseQ(float lo, float hi, std::vector<float>* q);

// The raw Q of each prior sample on the inputs the discriminator sees. With
// goals masked, the frozen critic's Q of the masked states (prior_q was
// computed on unmasked ones, and the baseline b is the Q of a masked state:
// exp(q - b) needs both from the same inputs); else the prior_q column,
// normalised with the file's [lo, hi], read back.
std::vector<float> PriorRawQ(const mtq::Batch& prior, const MtSac& frozen, bool masked, float lo,
                             float hi);

// How a relabelled reward includes the env reward.
enum class EnvReward {
  kNone,          // reward_scale * r_D
  kInsideScale,   // reward_scale * (r_D + r_env): the official QWALE code on dense tasks
  kOutsideScale,  // reward_scale * r_D + r_env: the seed's MT-QWALE variant
};
// mt-qwale-env-reward: the seed's; the other discriminator methods:
// single_life.add_env_reward (on by default: every task here is dense).
EnvReward EnvRewardOf(mtq::config::SingleLifeConfig::Method m,
                      const mtq::config::SingleLifeConfig& sl);

// SAC's config when it trains on relabelled rewards, which carry
// single_life.reward_scale already: its own scale 1 (v1's default of 2 on
// top made the discriminator's reward 20x).
mtq::config::SacConfig SacConfigForRelabelledRewards(mtq::config::SacConfig sac);

// 1 for the life's own task, and for every task when life_task < 0 (no
// life: no task is "another"); off_task_weight otherwise.
float TaskWeight(int32_t task, int life_task, float off_task_weight);
// Weight of prior sample i: TaskWeight(task[i]) * exp(q_i - baseline).
// q: normalised prior Q.
std::vector<float> PriorWeights(const float* q, const int32_t* task, int n, float baseline,
                                int life_task, float off_task_weight);
void PriorWeights(const float* q, const int32_t* task, int n, float baseline, int life_task,
                  float off_task_weight, float* out);

// Weighted BCE with logits, mean over n: (1/n) sum w_i [max(z,0) - z y + log(1 + e^-|z|)];
// dz (optional) gets w_i (sigmoid(z_i) - y_i) / n.
float WeightedBceWithLogits(int n, const float* z, const float* y, const float* w, float* dz);

class Discriminator {
 public:
  Discriminator(const mtq::config::DiscriminatorConfig& cfg, uint64_t seed);

  // One Adam step on prior (label 1, weights from prior.prior_q, baseline and
  // life_task; prior.prior_q empty = weight 1 * task_weight) and online (label 0,
  // weight 1). Returns the loss before the step.
  float Update(const mtq::Batch& prior, const mtq::Batch& online, float baseline, int life_task);
  // D(s) (or D(s, a)). Predict/RelabelRewards share mutable scratch: one thread at a time.
  void Predict(const mtq::Batch& b, std::vector<float>* d) const;
  // reward = reward_scale * (-log(1 - D(s) + 1e-10)), with b's env reward
  // added as `env` says.
  void RelabelRewards(mtq::Batch* b, float reward_scale, EnvReward env) const;

  mtq::nn::NetParams Export() const;
  void Import(const mtq::nn::NetParams& p);
  void SaveAdam(mtq::nn::AdamState* s) const { adam_.Save(s); }
  void LoadAdam(const mtq::nn::AdamState& s) { adam_.Load(s); }

  int in_dim() const { return mlp_.in_dim(); }
  nn::MLP& mlp() { return mlp_; }
  const nn::MLP& mlp() const { return mlp_; }
  // Loss and gradient (into mlp().grads()) of a prepared input (in_dim x n),
  // labels and weights, no step: exposed for the gradient tests.
  float LossAndGrad(const nn::MatRef& x, const float* y, const float* w, bool grads);

 private:
  void FillInput(const mtq::Batch& b, nn::Mat* x, int col0) const;

  mtq::config::DiscriminatorConfig cfg_;
  std::mt19937_64 rng_;
  nn::MLP mlp_;
  nn::Adam adam_;
  nn::Mat x_, xm_, dz_;
  std::vector<float> y_, w_, ym_, wm_, lam_, z_;
  std::vector<int> perm_;
  mutable nn::Mat px_, pout_, psa_, psb_;
};

}  // namespace mtq::rl

#endif  // MTQ_RL_QWALE_H_
