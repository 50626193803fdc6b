// Multi-task SAC (v2: twin Q + Polyak targets + learned per-task temperature;
// v1: the seed's value network + target, twin-Q min, fixed temperature) on the
// Eigen networks of core/nn. Observation 39 ++ task embedding (m = num_tasks)
// is the actor's input; the critics see [obs; embedding; action]. Every network
// has its own embedding (learned ones are trained with that network).
#ifndef MTQ_RL_SAC_H_
#define MTQ_RL_SAC_H_

#include <array>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "core/batch.h"
#include "core/nn/mlp.h"
#include "core/nn/optim.h"
#include "core/nn/tanh_gaussian.h"
#include "core/nn/two_lanes.h"
#include "idl/checkpoint.pb.h"
#include "idl/config.pb.h"
#include "idl/nn.pb.h"
#include "rl/sac_embedding.h"

namespace mtq::rl {

// An MLP whose input is [obs (39); task embedding (m); action (4) if with_action].
struct TaskNet {
  nn::MLP mlp;
  TaskEmbedding emb;
  nn::Adam adam;  // groups: {mlp, embedding}
  bool with_action = false;

  TaskNet() = default;
  TaskNet(EmbeddingKind kind, int num_tasks, int hidden, int layers, int out, bool with_action,
          float lr, bool layer_norm = false);
  int emb_row() const { return kObsDim; }
  int act_row() const { return kObsDim + emb.dim(); }
  // obs: 39 x B column-major (= sample-major Batch::obs); act: 4 x B or null.
  void SetInput(const float* obs, const int32_t* task, const float* act, int batch);
  const nn::Mat& Forward() { return mlp.Forward(); }
  void ZeroGrad() { emb.ZeroGrad(); }  // the MLP's Backward sets its grads
  void AdamStep() { adam.Step({{&mlp.params(), &mlp.grads()}, {&emb.params(), &emb.grads()}}); }
  void Save(mtq::ckpt::Module* m, const std::string& name, bool with_adam) const;
  void Load(const mtq::ckpt::Module& m, bool with_adam);
};

// The SAC soft target, per sample (pure, for tests):
//   y_i = scale r_i + gamma (1 - terminal_i) (min(q1t_i, q2t_i) - alpha_i logp_i)
void SoftTargets(int n, const float* reward, const uint8_t* terminal, const float* q1t,
                 const float* q2t, const float* logp, const float* alpha, float gamma, float scale,
                 float* y);
// The v1 target: y_i = scale r_i + gamma (1 - terminal_i) v_target_i
void ValueTargets(int n, const float* reward, const uint8_t* terminal, const float* vt, float gamma,
                  float scale, float* y);

// Inference-only actor for the actor processes. Keeps scratch buffers: use one
// Policy per thread.
class Policy {
 public:
  Policy() = default;
  // params from MtSac::ExportPolicy (actor MLP + embedding + meta); throws
  // std::runtime_error on metadata outside the bounds below (checked before
  // any allocation: a policy sample's metadata comes from the network).
  static Policy FromParams(const mtq::nn::NetParams& p);
  static constexpr int kMaxPolicyTasks = 64;    // config's sac.num_tasks bound
  static constexpr int kMaxPolicyLayers = 16;   // linear layers
  static constexpr int kMaxPolicyWidth = 4096;  // units a layer
  std::array<float, 4> Act(const float* obs39, int task, bool deterministic, std::mt19937_64& rng);
  // n samples at once: obs sample-major (n*39), actions out (n*4).
  void ActBatch(const float* obs, const int32_t* task, int n, bool deterministic,
                std::mt19937_64& rng, float* actions);
  int num_tasks() const { return emb_.num_tasks(); }
  EmbeddingKind embedding_kind() const { return emb_.kind(); }

 private:
  nn::MLP mlp_;
  TaskEmbedding emb_;
  nn::Mat x_, out_, sa_, sb_, eps_, a_;
  nn::TanhGaussianHead head_{kActDim};
};

struct UpdateStats {
  float critic_loss = 0, actor_loss = 0, alpha_loss = 0, value_loss = 0, mean_q = 0,
        mean_entropy = 0;
  float bc_loss = 0;         // the behaviour-cloning term (0 without demo rows)
  float bc_filtered = 0;     // share of demo rows the Q-filter kept (1 without a filter)
  std::vector<float> alpha;  // per task (v1: the fixed temperature)
};

// base with the network shape (version, embedding, hidden, layers, num_tasks,
// critic_layer_norm) of the MtSac that wrote the checkpoint, where the
// checkpoint says (meta "sac.config"); the learning settings stay base's. For
// readers of a prior (single lives, the frozen critic) whose config should not
// have to repeat how the prior was built.
mtq::config::SacConfig WithArchitectureOf(const mtq::ckpt::Checkpoint& c,
                                          mtq::config::SacConfig base);
// The reward scale the checkpoint's critic was trained at (its sac.config:
// reward_scale, SAC v1's default of 2 when unset; 1 with no sac.config).
float TrainedRewardScale(const mtq::ckpt::Checkpoint& c);

// What the actor step optimises.
enum class ActorObjective {
  kSac,               // alpha logp - min Q (+ the BC term on demo rows when bc_weight > 0)
  kBehaviourCloning,  // the warm start: alpha logp + ||tanh(mu) - a_demo||^2 on demo rows
};

class MtSac {
 public:
  MtSac(const mtq::config::SacConfig& cfg, uint64_t seed);

  void set_actor_objective(ActorObjective o) { objective_ = o; }
  // 1 or 2 threads for the update (nn::TwoLanes): the twin critics, and the
  // policy's forward beside a critic, on a lane each. The results are the
  // same for either count.
  void set_threads(int threads);
  int threads() const { return lanes_->lanes(); }
  ActorObjective actor_objective() const { return objective_; }

  // One update on a batch (any size >= 1; tasks in [0, num_tasks)). After the
  // first call at a batch size, UpdateInPlace allocates nothing; Update copies
  // the stats (one small vector).
  UpdateStats Update(const mtq::Batch& b) { return UpdateInPlace(b); }
  const UpdateStats& UpdateInPlace(const mtq::Batch& b);

  mtq::nn::NetParams ExportPolicy() const;
  void Save(mtq::ckpt::Checkpoint* c) const;
  void Load(const mtq::ckpt::Checkpoint& c);  // throws std::runtime_error on a mismatch
  // First critic head Q1(s, a) of the batch (size values). Uses mutable scratch:
  // not safe to call concurrently on one MtSac.
  void CriticQ1(const mtq::Batch& b, std::vector<float>* q) const;
  uint64_t update_step() const { return step_; }
  const mtq::config::SacConfig& config() const { return cfg_; }
  bool v1() const { return v1_; }
  float reward_scale() const { return reward_scale_; }
  // Multiply-adds of one update at batch B (for GFLOP/s = 2 * MACs / s).
  int64_t MacsPerUpdate(int batch) const;
  // The layer sizes of the networks an update trains (actor, critics; v1's
  // value net), input first: the shapes nn::FastestGemm times.
  std::vector<std::vector<int>> LayerSizes() const;

  // --- The phases of UpdateInPlace, public for the gradient tests. -----------
  // Each *Loss zeroes and (when grads) fills the gradients of the networks its
  // loss trains; noise is the one of the last SampleNoise.
  void SampleNoise(int batch);
  float CriticLoss(const mtq::Batch& b, bool grads);  // q1, q2 (+ their embeddings)
  float ActorLoss(const mtq::Batch& b, bool grads);   // actor (+ embedding), BC term included
  float AlphaLoss(const mtq::Batch& b, bool grads);   // v2; log-probs of the last ActorLoss
  float ValueLoss(const mtq::Batch& b, bool grads);   // v1; uses the last ActorLoss' samples
  enum class Net { kActor, kQ1, kQ2, kValue, kQ1Target, kQ2Target, kValueTarget };
  TaskNet& net(Net n);
  const TaskNet& net(Net n) const;
  nn::Vec& log_alpha() { return log_alpha_; }
  const nn::Vec& log_alpha_grad() const { return log_alpha_grad_; }
  const nn::RowVec& last_targets() const { return y_; }

 private:
  void ComputeAlpha(const mtq::Batch& b);
  void QForward(TaskNet* q, const mtq::Batch& b, const float* action);
  void PolicyForward(const mtq::Batch& b);  // actor_ and head_ on b.obs with eps_
  // The squared TD error of q's output against y_; with grads, q's gradients
  // (dq, d_in: its scratch).
  float CriticHeadBackward(TaskNet* q, const mtq::Batch& b, float s, bool grads, nn::Mat* dq,
                           nn::Mat* d_in);
  // CriticLoss; policy_forward_too also runs PolicyForward (for the actor step)
  // on the lane that would otherwise wait.
  float CriticStep(const mtq::Batch& b, bool grads, bool policy_forward_too);
  // ActorLoss after PolicyForward.
  float ActorFromPolicy(const mtq::Batch& b, bool grads);

  mtq::config::SacConfig cfg_;
  bool v1_;
  int m_;
  float gamma_, tau_, reward_scale_, target_entropy_;
  std::mt19937_64 rng_;
  TaskNet actor_, q1_, q2_, q1t_, q2t_, v_, vt_;
  nn::Vec log_alpha_, log_alpha_grad_;
  nn::Adam alpha_adam_;
  nn::TanhGaussianHead head_{kActDim}, head_next_{kActDim};
  nn::Mat eps_, eps_next_, d_act_, d_act2_, d_out_, d_in_, d_in2_, dq1_, dq2_;
  nn::RowVec y_, alpha_s_, minq_new_, dlogp_, q1_cache_;
  // Adds the BC term of the demo rows to the loss and (grads) to d_out_.
  float AddBehaviourCloning(const mtq::Batch& b, bool grads);

  uint64_t step_ = 0;
  ActorObjective objective_ = ActorObjective::kSac;
  float bc_kept_ = 1.f;
  UpdateStats stats_;
  mutable nn::Mat cq_in_, cq_out_, cq_sa_, cq_sb_;
  std::unique_ptr<nn::TwoLanes> lanes_;
};

}  // namespace mtq::rl

#endif  // MTQ_RL_SAC_H_
