#include "rl/sac.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <google/protobuf/text_format.h>

#include "core/nn/random.h"
#include "core/nn/serialize.h"

namespace mtq::rl {

using mtq::config::SacConfig;
using nn::Mat;

// --- TaskNet ----------------------------------------------------------------
TaskNet::TaskNet(EmbeddingKind kind, int num_tasks, int hidden, int layers, int out,
                 bool with_action_in, float lr, bool layer_norm)
    : emb(kind, num_tasks), with_action(with_action_in) {
  std::vector<int> sizes{kObsDim + num_tasks + (with_action ? kActDim : 0)};
  for (int l = 0; l < layers; ++l) sizes.push_back(hidden);
  sizes.push_back(out);
  mlp = nn::MLP(sizes, layer_norm);
  adam = nn::Adam(
      {static_cast<size_t>(mlp.params().size()), static_cast<size_t>(emb.params().size())}, lr);
}

void TaskNet::SetInput(const float* obs, const int32_t* task, const float* act, int batch) {
  Mat& x = mlp.input(batch);
  x.topRows(kObsDim) = nn::CMatMap(obs, kObsDim, batch);
  emb.Fill(task, batch, &x, kObsDim);
  if (with_action) x.bottomRows(kActDim) = nn::CMatMap(act, kActDim, batch);
}

void TaskNet::Save(mtq::ckpt::Module* m, const std::string& name, bool with_adam) const {
  m->set_name(name);
  nn::NetParams* p = m->mutable_params();
  p->set_kind(name);
  mlp.Save(p, "");
  emb.Save(p, "emb.");
  if (with_adam) adam.Save(m->mutable_adam());
}

void TaskNet::Load(const mtq::ckpt::Module& m, bool with_adam) {
  mlp.Load(m.params(), "");
  emb.Load(m.params(), "emb.");
  if (with_adam) adam.Load(m.adam());
}

// --- targets ------------------------------------------------------------------
void SoftTargets(int n, const float* reward, const uint8_t* terminal, const float* q1t,
                 const float* q2t, const float* logp, const float* alpha, float gamma, float scale,
                 float* y) {
  for (int i = 0; i < n; ++i) {
    const float not_done = terminal[i] ? 0.f : 1.f;
    y[i] = scale * reward[i] + gamma * not_done * (std::min(q1t[i], q2t[i]) - alpha[i] * logp[i]);
  }
}

void ValueTargets(int n, const float* reward, const uint8_t* terminal, const float* vt, float gamma,
                  float scale, float* y) {
  for (int i = 0; i < n; ++i) {
    const float not_done = terminal[i] ? 0.f : 1.f;
    y[i] = scale * reward[i] + gamma * not_done * vt[i];
  }
}

// --- Policy -------------------------------------------------------------------
Policy Policy::FromParams(const nn::NetParams& p) {
  // The metadata comes from the network: checked before it sizes anything.
  const int num_tasks = std::stoi(nn::GetMeta(p, "emb.num_tasks"));
  if (num_tasks < 1 || num_tasks > kMaxPolicyTasks)
    throw std::runtime_error("Policy: emb.num_tasks " + std::to_string(num_tasks) +
                             " outside [1, " + std::to_string(kMaxPolicyTasks) + "]");
  const std::vector<int> sizes = nn::ParseSizes(nn::GetMeta(p, "sizes"));
  if (sizes.size() < 2 || sizes.size() > kMaxPolicyLayers + 1 ||
      std::any_of(sizes.begin(), sizes.end(), [](int s) { return s < 1 || s > kMaxPolicyWidth; }))
    throw std::runtime_error("Policy: actor sizes " + nn::GetMeta(p, "sizes") +
                             " outside the bounds (at most " + std::to_string(kMaxPolicyLayers) +
                             " layers of at most " + std::to_string(kMaxPolicyWidth) + ")");
  Policy pol;
  pol.emb_ = TaskEmbedding(ParseEmbeddingName(nn::GetMeta(p, "emb.embedding")), num_tasks);
  pol.emb_.Load(p, "emb.");
  if (sizes.front() != kObsDim + pol.emb_.dim() || sizes.back() != 2 * kActDim)
    throw std::runtime_error("Policy: unexpected actor sizes " + nn::GetMeta(p, "sizes"));
  pol.mlp_ = nn::MLP(sizes);
  pol.mlp_.Load(p, "");
  return pol;
}

void Policy::ActBatch(const float* obs, const int32_t* task, int n, bool deterministic,
                      std::mt19937_64& rng, float* actions) {
  x_.resize(mlp_.in_dim(), n);
  x_.topRows(kObsDim) = nn::CMatMap(obs, kObsDim, n);
  emb_.Fill(task, n, &x_, kObsDim);
  mlp_.Predict(x_, &out_, &sa_, &sb_);
  nn::MatMap a(actions, kActDim, n);
  if (deterministic) {
    a = out_.topRows(kActDim).array().tanh().matrix();
  } else {
    eps_.resize(kActDim, n);
    nn::FillNormal(rng, eps_.data(), eps_.size());
    head_.Forward(out_, eps_);
    a = head_.action();
  }
}

std::array<float, 4> Policy::Act(const float* obs39, int task, bool deterministic,
                                 std::mt19937_64& rng) {
  std::array<float, 4> a{};
  const int32_t t = task;
  ActBatch(obs39, &t, 1, deterministic, rng, a.data());
  return a;
}

SacConfig WithArchitectureOf(const mtq::ckpt::Checkpoint& c, SacConfig base) {
  auto it = c.meta().find("sac.config");
  if (it == c.meta().end()) return base;
  SacConfig written;
  if (!google::protobuf::TextFormat::ParseFromString(it->second, &written))
    throw std::runtime_error("checkpoint: unreadable sac.config");
  base.set_version(written.version());
  base.set_embedding(written.embedding());
  base.set_hidden(written.hidden());
  base.set_layers(written.layers());
  base.set_num_tasks(written.num_tasks());
  base.set_critic_layer_norm(written.critic_layer_norm());
  return base;
}

float TrainedRewardScale(const mtq::ckpt::Checkpoint& c) {
  auto it = c.meta().find("sac.config");
  if (it == c.meta().end()) return SacConfig().reward_scale();
  SacConfig written;
  if (!google::protobuf::TextFormat::ParseFromString(it->second, &written))
    throw std::runtime_error("checkpoint: unreadable sac.config");
  if (written.version() == SacConfig::V1 && !written.has_reward_scale()) return 2.f;
  return written.reward_scale();
}

// --- MtSac --------------------------------------------------------------------
MtSac::MtSac(const SacConfig& cfg, uint64_t seed)
    : cfg_(cfg),
      v1_(cfg.version() == SacConfig::V1),
      m_(static_cast<int>(cfg.num_tasks())),
      gamma_(cfg.gamma()),
      tau_(cfg.tau()),
      reward_scale_((v1_ && !cfg.has_reward_scale()) ? 2.f : cfg.reward_scale()),
      target_entropy_(-static_cast<float>(kActDim)),
      rng_(seed),
      lanes_(std::make_unique<nn::TwoLanes>(1)) {
  const int H = static_cast<int>(cfg.hidden()), L = static_cast<int>(cfg.layers());
  const EmbeddingKind kind = cfg.embedding();
  actor_ = TaskNet(kind, m_, H, L, 2 * kActDim, false, cfg.actor_lr());
  const bool ln = cfg.critic_layer_norm();
  q1_ = TaskNet(kind, m_, H, L, 1, true, cfg.critic_lr(), ln);
  q2_ = TaskNet(kind, m_, H, L, 1, true, cfg.critic_lr(), ln);
  for (TaskNet* n : {&actor_, &q1_, &q2_}) {
    n->mlp.XavierInit(rng_);
    n->emb.Init(rng_);
  }
  if (v1_) {
    v_ = TaskNet(kind, m_, H, L, 1, false, cfg.value_lr(), ln);
    v_.mlp.XavierInit(rng_);
    v_.emb.Init(rng_);
    vt_ = v_;
  } else {
    q1t_ = q1_;
    q2t_ = q2_;
  }
  log_alpha_ = nn::Vec::Constant(m_, std::log(std::max(cfg.init_alpha(), 1e-8f)));
  log_alpha_grad_ = nn::Vec::Zero(m_);
  alpha_adam_ = nn::Adam({static_cast<size_t>(m_)}, cfg.alpha_lr());
  stats_.alpha.assign(m_, 0.f);
}

TaskNet& MtSac::net(Net n) {
  switch (n) {
    case Net::kActor:
      return actor_;
    case Net::kQ1:
      return q1_;
    case Net::kQ2:
      return q2_;
    case Net::kValue:
      return v_;
    case Net::kQ1Target:
      return q1t_;
    case Net::kQ2Target:
      return q2t_;
    case Net::kValueTarget:
      return vt_;
  }
  throw std::invalid_argument("MtSac::net");
}
const TaskNet& MtSac::net(Net n) const { return const_cast<MtSac*>(this)->net(n); }

void MtSac::SampleNoise(int B) {
  eps_.resize(kActDim, B);
  nn::FillNormal(rng_, eps_.data(), eps_.size());
  if (!v1_) {
    eps_next_.resize(kActDim, B);
    nn::FillNormal(rng_, eps_next_.data(), eps_next_.size());
  }
}

void MtSac::ComputeAlpha(const Batch& b) {
  alpha_s_.resize(b.size);
  for (int i = 0; i < b.size; ++i) {
    const int k = b.task[i];
    if (k < 0 || k >= m_) throw std::out_of_range("MtSac: task id " + std::to_string(k));
    alpha_s_(i) = v1_ ? cfg_.fixed_alpha() : std::exp(log_alpha_(k));
  }
}

void MtSac::QForward(TaskNet* q, const Batch& b, const float* action) {
  q->SetInput(b.obs.data(), b.task.data(), action, b.size);
  q->Forward();
}

void MtSac::PolicyForward(const Batch& b) {
  actor_.SetInput(b.obs.data(), b.task.data(), nullptr, b.size);
  head_.Forward(actor_.Forward(), eps_);
}

float MtSac::CriticHeadBackward(TaskNet* q, const Batch& b, float s, bool grads, Mat* dq,
                                Mat* d_in) {
  const auto err = q->mlp.output().row(0) - y_;
  const float squared = err.squaredNorm();
  if (grads) {
    q->ZeroGrad();
    dq->resize(1, b.size);
    dq->row(0) = s * err;
    const bool learned = q->emb.learned();
    q->mlp.Backward(*dq, true, learned ? d_in : nullptr, kObsDim, m_);
    if (learned) q->emb.Accumulate(b.task.data(), b.size, *d_in);
  }
  return squared;
}

float MtSac::CriticStep(const Batch& b, bool grads, bool policy_forward_too) {
  const int B = b.size;
  ComputeAlpha(b);
  y_.resize(B);
  // Lane one: what the targets need (the next action, or v1's target value);
  // lane two: Q1(s, a).
  lanes_->Run(
      [&] {
        if (v1_) {
          vt_.SetInput(b.next_obs.data(), b.task.data(), nullptr, B);
          vt_.Forward();
        } else {
          actor_.SetInput(b.next_obs.data(), b.task.data(), nullptr, B);
          head_next_.Forward(actor_.Forward(), eps_next_);
        }
      },
      [&] { QForward(&q1_, b, b.action.data()); });
  if (v1_) {
    ValueTargets(B, b.reward.data(), b.terminal.data(), vt_.mlp.output().data(), gamma_,
                 reward_scale_, y_.data());
  } else {
    lanes_->Run(
        [&] {
          q1t_.SetInput(b.next_obs.data(), b.task.data(), head_next_.action().data(), B);
          q1t_.Forward();
        },
        [&] {
          q2t_.SetInput(b.next_obs.data(), b.task.data(), head_next_.action().data(), B);
          q2t_.Forward();
        });
    SoftTargets(B, b.reward.data(), b.terminal.data(), q1t_.mlp.output().data(),
                q2t_.mlp.output().data(), head_next_.log_prob().data(), alpha_s_.data(), gamma_,
                reward_scale_, y_.data());
  }
  const float c = v1_ ? 0.5f : 1.f;  // v1: the seed's 0.5 * MSE per head
  const float s = 2.f * c / B;
  float sq1 = 0, sq2 = 0;
  // Q1's backward (and the actor step's policy forward, which needs no critic)
  // beside Q2's forward and backward: the two lanes' loads match.
  lanes_->Run(
      [&] {
        sq1 = CriticHeadBackward(&q1_, b, s, grads, &dq1_, &d_in_);
        if (policy_forward_too) PolicyForward(b);
      },
      [&] {
        QForward(&q2_, b, b.action.data());
        sq2 = CriticHeadBackward(&q2_, b, s, grads, &dq2_, &d_in2_);
      });
  q1_cache_ = q1_.mlp.output().row(0);
  return c * (sq1 + sq2) / B;
}

float MtSac::CriticLoss(const Batch& b, bool grads) { return CriticStep(b, grads, false); }

float MtSac::ActorLoss(const Batch& b, bool grads) {
  ComputeAlpha(b);
  PolicyForward(b);
  return ActorFromPolicy(b, grads);
}

float MtSac::ActorFromPolicy(const Batch& b, bool grads) {
  const int B = b.size;
  const nn::RowVec& logp = head_.log_prob();
  // The warm start still evaluates Q (the v1 value target reads it) but takes no gradient from it.
  const bool q_grads = grads && objective_ == ActorObjective::kSac;
  lanes_->Run([&] { QForward(&q1_, b, head_.action().data()); },
              [&] { QForward(&q2_, b, head_.action().data()); });
  const Mat& qa = q1_.mlp.output();
  const Mat& qb = q2_.mlp.output();
  minq_new_.resize(B);
  minq_new_ = qa.row(0).cwiseMin(qb.row(0));
  if (q_grads) {
    dq1_.resize(1, B);
    dq2_.resize(1, B);
    const float s = -1.f / B;
    for (int i = 0; i < B; ++i) {
      const bool first = qa(0, i) <= qb(0, i);
      dq1_(0, i) = first ? s : 0.f;
      dq2_(0, i) = first ? 0.f : s;
    }
    lanes_->Run([&] { q1_.mlp.Backward(dq1_, false, &d_act_, q1_.act_row(), kActDim); },
                [&] { q2_.mlp.Backward(dq2_, false, &d_act2_, q2_.act_row(), kActDim); });
    d_act_ += d_act2_;
  } else if (grads) {
    d_act_.setZero(kActDim, B);
  }
  float loss = objective_ == ActorObjective::kSac
                   ? (alpha_s_.cwiseProduct(logp) - minq_new_).sum() / B
                   : alpha_s_.cwiseProduct(logp).sum() / B;
  if (grads) {
    dlogp_.resize(B);
    dlogp_ = alpha_s_ * (1.f / B);
    head_.Backward(d_act_, dlogp_, &d_out_);
  }
  loss += AddBehaviourCloning(b, grads);
  if (grads) {
    actor_.ZeroGrad();
    const bool learned = actor_.emb.learned();
    actor_.mlp.Backward(d_out_, true, learned ? &d_in_ : nullptr, kObsDim, m_, lanes_.get());
    if (learned) actor_.emb.Accumulate(b.task.data(), B, d_in_);
  }
  return loss;
}

float MtSac::AddBehaviourCloning(const Batch& b, bool grads) {
  const int D = std::min(b.demo_count, b.size);
  const bool cloning = objective_ == ActorObjective::kBehaviourCloning;
  stats_.bc_loss = 0;
  bc_kept_ = 1.f;
  if (D <= 0 || (!cloning && cfg_.bc_weight() <= 0)) return 0.f;
  // TD3+BC's scaling: the weight is relative to the batch's mean |Q| (of the
  // critic step's Q(s, a), which the actor does not move).
  const float mean_abs_q =
      q1_cache_.size() == b.size ? q1_cache_.cwiseAbs().mean() : minq_new_.cwiseAbs().mean();
  const float scale = cloning ? 1.f : cfg_.bc_weight() * mean_abs_q;
  const bool filter = !cloning && cfg_.bc_q_filter() && q1_cache_.size() >= D;
  const Mat& out = actor_.mlp.output();
  double loss = 0;
  int kept = 0;
  for (int i = 0; i < D; ++i) {
    // Clone only where the critic rates the demo action at least as high as the policy's.
    if (filter && q1_cache_(i) < minq_new_(i)) continue;
    ++kept;
    for (int j = 0; j < kActDim; ++j) {
      const float t = std::tanh(out(j, i));
      const float diff = t - b.action[static_cast<size_t>(i) * kActDim + j];
      loss += diff * diff;
      if (grads) d_out_(j, i) += scale * 2.f * diff * (1.f - t * t) / D;
    }
  }
  bc_kept_ = static_cast<float>(kept) / D;
  stats_.bc_loss = static_cast<float>(loss / D);
  return scale * stats_.bc_loss;
}

float MtSac::AlphaLoss(const Batch& b, bool grads) {
  if (v1_) return 0.f;
  const int B = b.size;
  const nn::RowVec& logp = head_.log_prob();
  double loss = 0;
  if (grads) log_alpha_grad_.setZero();
  for (int i = 0; i < B; ++i) {
    const int k = b.task[i];
    const float term = -std::exp(log_alpha_(k)) * (logp(i) + target_entropy_) / B;
    loss += term;
    if (grads) log_alpha_grad_(k) += term;  // d/d log_alpha of -e^la * t is -e^la * t
  }
  return static_cast<float>(loss);
}

float MtSac::ValueLoss(const Batch& b, bool grads) {
  if (!v1_) return 0.f;
  const int B = b.size;
  v_.SetInput(b.obs.data(), b.task.data(), nullptr, B);
  const Mat& v = v_.Forward();
  const nn::RowVec& logp = head_.log_prob();
  dq1_.resize(1, B);
  float loss = 0;
  for (int i = 0; i < B; ++i) {
    const float target = minq_new_(i) - alpha_s_(i) * logp(i);
    const float d = v(0, i) - target;
    loss += 0.5f * d * d;
    dq1_(0, i) = d / B;
  }
  if (grads) {
    v_.ZeroGrad();
    const bool learned = v_.emb.learned();
    v_.mlp.Backward(dq1_, true, learned ? &d_in_ : nullptr, kObsDim, m_);
    if (learned) v_.emb.Accumulate(b.task.data(), B, d_in_);
  }
  return loss / B;
}

const UpdateStats& MtSac::UpdateInPlace(const Batch& b) {
  if (b.size <= 0) throw std::invalid_argument("MtSac::Update: empty batch");
  SampleNoise(b.size);
  stats_.critic_loss = CriticStep(b, true, /*policy_forward_too=*/true);
  // One clip over both critics (their joint norm), then each critic's Adam
  // step and its target's Polyak average on its own lane: nothing below
  // reads the targets, and the actor step reads the critics after this.
  const float clip = nn::ClipScale(nn::SquaredNorm({&q1_.mlp.grads(), &q1_.emb.grads()}) +
                                       nn::SquaredNorm({&q2_.mlp.grads(), &q2_.emb.grads()}),
                                   cfg_.grad_clip_critic());
  const auto critic_step = [&](TaskNet* q, TaskNet* target) {
    if (clip != 1.f) {
      q->mlp.grads() *= clip;
      q->emb.grads() *= clip;
    }
    q->AdamStep();
    if (!v1_) {
      nn::Polyak(q->mlp.params(), &target->mlp.params(), tau_);
      nn::Polyak(q->emb.params(), &target->emb.params(), tau_);
    }
  };
  lanes_->Run([&] { critic_step(&q1_, &q1t_); }, [&] { critic_step(&q2_, &q2t_); });
  stats_.mean_q = q1_cache_.mean();
  stats_.actor_loss = ActorFromPolicy(b, true);  // on CriticStep's policy forward
  stats_.bc_filtered = bc_kept_;
  nn::ClipGradNorm({&actor_.mlp.grads(), &actor_.emb.grads()}, cfg_.grad_clip_actor());
  actor_.AdamStep();
  stats_.mean_entropy = -head_.log_prob().mean();
  if (v1_) {
    stats_.value_loss = ValueLoss(b, true);
    v_.AdamStep();
    nn::Polyak(v_.mlp.params(), &vt_.mlp.params(), tau_);
    nn::Polyak(v_.emb.params(), &vt_.emb.params(), tau_);
    for (int k = 0; k < m_; ++k) stats_.alpha[k] = cfg_.fixed_alpha();
  } else {
    stats_.alpha_loss = AlphaLoss(b, true);
    alpha_adam_.Step(&log_alpha_, log_alpha_grad_);
    for (int k = 0; k < m_; ++k) stats_.alpha[k] = std::exp(log_alpha_(k));
  }
  ++step_;
  return stats_;
}

void MtSac::set_threads(int threads) {
  if (threads == lanes_->lanes()) return;
  lanes_ = std::make_unique<nn::TwoLanes>(threads);
}

nn::NetParams MtSac::ExportPolicy() const {
  nn::NetParams p;
  p.set_kind("actor");
  actor_.mlp.Save(&p, "");
  actor_.emb.Save(&p, "emb.");
  (*p.mutable_meta())["obs_dim"] = std::to_string(kObsDim);
  (*p.mutable_meta())["act_dim"] = std::to_string(kActDim);
  (*p.mutable_meta())["update_step"] = std::to_string(step_);
  return p;
}

void MtSac::Save(mtq::ckpt::Checkpoint* c) const {
  c->Clear();
  c->set_update_step(step_);
  actor_.Save(c->add_module(), "actor", true);
  q1_.Save(c->add_module(), "q1", true);
  q2_.Save(c->add_module(), "q2", true);
  if (v1_) {
    v_.Save(c->add_module(), "value", true);
    vt_.Save(c->add_module(), "value_target", false);
  } else {
    q1t_.Save(c->add_module(), "q1_target", false);
    q2t_.Save(c->add_module(), "q2_target", false);
  }
  mtq::ckpt::Module* la = c->add_module();
  la->set_name("log_alpha");
  la->mutable_params()->set_kind("log_alpha");
  nn::PutTensor(la->mutable_params(), "log_alpha", {m_}, log_alpha_.data());
  alpha_adam_.Save(la->mutable_adam());
  std::ostringstream rs;
  rs << rng_;
  c->set_rng_state(rs.str());
  auto& meta = *c->mutable_meta();
  meta["sac.version"] = SacConfig::Version_Name(cfg_.version());
  meta["sac.embedding"] = EmbeddingName(cfg_.embedding());
  meta["sac.num_tasks"] = std::to_string(m_);
  meta["sac.hidden"] = std::to_string(cfg_.hidden());
  meta["sac.layers"] = std::to_string(cfg_.layers());
  meta["sac.critic_layer_norm"] = cfg_.critic_layer_norm() ? "1" : "0";
  // What a config-free reader (mtq-eval --checkpoint) needs to rebuild this MtSac.
  std::string text;
  if (google::protobuf::TextFormat::PrintToString(cfg_, &text)) meta["sac.config"] = text;
}

void MtSac::Load(const mtq::ckpt::Checkpoint& c) {
  auto check = [&](const char* key, const std::string& want) {
    auto it = c.meta().find(key);
    if (it == c.meta().end() || it->second != want)
      throw std::runtime_error(std::string("checkpoint ") + key + " differs from the config (" +
                               want + ")");
  };
  check("sac.version", SacConfig::Version_Name(cfg_.version()));
  check("sac.embedding", EmbeddingName(cfg_.embedding()));
  check("sac.num_tasks", std::to_string(m_));
  check("sac.hidden", std::to_string(cfg_.hidden()));
  check("sac.layers", std::to_string(cfg_.layers()));
  if (c.meta().count("sac.critic_layer_norm") || cfg_.critic_layer_norm())
    check("sac.critic_layer_norm", cfg_.critic_layer_norm() ? "1" : "0");
  auto find = [&](const std::string& name) -> const mtq::ckpt::Module& {
    for (const auto& m : c.module())
      if (m.name() == name) return m;
    throw std::runtime_error("checkpoint: module " + name + " missing");
  };
  actor_.Load(find("actor"), true);
  q1_.Load(find("q1"), true);
  q2_.Load(find("q2"), true);
  if (v1_) {
    v_.Load(find("value"), true);
    vt_.Load(find("value_target"), false);
  } else {
    q1t_.Load(find("q1_target"), false);
    q2t_.Load(find("q2_target"), false);
  }
  const auto& la = find("log_alpha");
  nn::GetTensor(la.params(), "log_alpha", m_, log_alpha_.data());
  alpha_adam_.Load(la.adam());
  std::istringstream rs(c.rng_state());
  rs >> rng_;
  if (!rs) throw std::runtime_error("checkpoint: bad rng_state");
  step_ = c.update_step();
}

void MtSac::CriticQ1(const Batch& b, std::vector<float>* q) const {
  const int B = b.size;
  cq_in_.resize(q1_.mlp.in_dim(), B);
  cq_in_.topRows(kObsDim) = nn::CMatMap(b.obs.data(), kObsDim, B);
  q1_.emb.Fill(b.task.data(), B, &cq_in_, kObsDim);
  cq_in_.bottomRows(kActDim) = nn::CMatMap(b.action.data(), kActDim, B);
  q1_.mlp.Predict(cq_in_, &cq_out_, &cq_sa_, &cq_sb_);
  q->assign(cq_out_.data(), cq_out_.data() + B);
}

std::vector<std::vector<int>> MtSac::LayerSizes() const {
  std::vector<std::vector<int>> sizes = {actor_.mlp.sizes(), q1_.mlp.sizes(), q2_.mlp.sizes()};
  if (v1_) sizes.push_back(v_.mlp.sizes());
  return sizes;
}

int64_t MtSac::MacsPerUpdate(int B) const {
  auto first = [](const nn::MLP& m) { return static_cast<int64_t>(m.sizes()[0]) * m.sizes()[1]; };
  const int64_t a = actor_.mlp.MacsPerSample(), q = q1_.mlp.MacsPerSample();
  const int64_t a_ig = a - first(actor_.mlp);  // input grads, layers > 0
  const int64_t q_ig = q - first(q1_.mlp);
  const int64_t q_act = static_cast<int64_t>(kActDim) * q1_.mlp.sizes()[1];
  int64_t per = 0;
  per += 2 * (q + q + q_ig);              // critics: forward, weight grads, input grads
  per += a + 2 * q + 2 * (q_ig + q_act);  // actor step: forward, critics fwd + input grads
  per += a + a_ig;                        // actor weight grads + input grads
  if (v1_) {
    const int64_t v = v_.mlp.MacsPerSample();
    per += v + 2 * v;  // value target forward, value fwd + weight grads
  } else {
    per += a + 2 * q;  // next actions + target critics
  }
  return per * B;
}

}  // namespace mtq::rl
