#include "single_life/life.h"

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>

#include "core/crc32.h"
#include "core/json.h"
#include "core/nn/gemm.h"
#include "rl/checkpointer.h"
#include "rl/qwale.h"
#include "rl/sac.h"
#include "storage/dataset.h"
#include "tasks/novelty.h"
#include "tasks/task.h"

namespace mtq::single_life {
namespace {

using SL = mtq::config::SingleLifeConfig;

// splitmix64: a tiny portable generator for the buffer's sampling.
uint64_t Next(uint64_t* s) {
  uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Item indices of src that belong to only_task (every item when < 0).
std::vector<int64_t> OfTask(const mtq::Batch& src, int only_task) {
  std::vector<int64_t> idx;
  for (int64_t i = 0; i < src.size; ++i)
    if (only_task < 0 || src.task[i] == only_task) idx.push_back(i);
  return idx;
}

// Item indices of src that belong to any task but `task`.
std::vector<int64_t> OfOtherTasks(const mtq::Batch& src, int task) {
  std::vector<int64_t> idx;
  for (int64_t i = 0; i < src.size; ++i)
    if (src.task[i] != task) idx.push_back(i);
  return idx;
}

// The SAC buffer's prior part: at most `keep` items (all when keep < 0) of
// only_task's data, or of every task's, shared evenly and the newest of each.
// An even share, not the plain last `keep`: an export lists the tasks one
// after another, so its tail is the last tasks' alone. The newest of each
// task are the final policy's: for a prior larger than `keep`, trim it first
// with mtq-prior's uniform sample (the shipped prior is 7,500 a task), or the
// buffer loses the older good states (docs/results.md). A share a
// task cannot fill is not handed to the others.
mtq::Batch BufferPrior(const mtq::Batch& prior, int64_t keep, int only_task) {
  mtq::Batch mine = Subset(prior, OfTask(prior, only_task));
  if (keep < 0 || mine.size <= keep) return mine;
  std::set<int32_t> tasks(mine.task.begin(), mine.task.end());
  const int64_t share = keep / static_cast<int64_t>(tasks.size());
  if (share == 0) return Subset(mine, {});
  mine.prior_q.clear();
  return storage::KeepNewestPerTask(mine, share);
}

// One transition as a batch of one: the baseline's input, and the trace's.
void CopyStep(const tasks::Observation& obs, const tasks::Action& act,
              const tasks::Observation& next, int task, mtq::Batch* out) {
  std::copy(obs.begin(), obs.end(), out->obs.begin());
  std::copy(next.begin(), next.end(), out->next_obs.begin());
  std::copy(act.begin(), act.end(), out->action.begin());
  out->task[0] = task;
}

// A uniform draw in [0, 1) from the buffer's generator.
double Uniform(uint64_t* rng) { return static_cast<double>(Next(rng) >> 11) * 0x1.0p-53; }

}  // namespace

void SampleShared(const mtq::Batch& own, const mtq::Batch& other, float own_share, int n,
                  uint64_t* rng, mtq::Batch* out) {
  if (own.size == 0 && other.size == 0) throw std::logic_error("SampleShared: no data");
  out->Resize(n);
  const bool with_q = !own.prior_q.empty() || !other.prior_q.empty();
  if (with_q)
    out->prior_q.resize(n);
  else
    out->prior_q.clear();
  for (int j = 0; j < n; ++j) {
    const bool from_own = other.size == 0 || (own.size > 0 && Uniform(rng) < own_share);
    const mtq::Batch& src = from_own ? own : other;
    CopyItem(src, static_cast<int64_t>(Next(rng) % static_cast<uint64_t>(src.size)), out, j);
  }
}

Prior LoadPrior(const std::string& dir) {
  namespace fs = std::filesystem;
  Prior p;
  const std::string data = (fs::path(dir) / "prior.mtqd").string();
  const std::string ckpt = (fs::path(dir) / "checkpoint.bin").string();
  if (!fs::exists(data)) throw std::runtime_error("no prior dataset " + data);
  if (!fs::exists(ckpt)) throw std::runtime_error("no prior checkpoint " + ckpt);
  storage::Dataset d = storage::ReadDataset(data);
  p.data = std::move(d.data);
  const bool has_column = !p.data.prior_q.empty();
  if (!has_column) p.data.prior_q.assign(p.data.size, 0.f);
  const bool has_range = storage::PriorQRange(d.meta, &p.q_min, &p.q_max);  // else [0, 1]
  p.has_q = has_column && has_range;
  p.checkpoint = mtq::rl::Checkpointer::Read(ckpt);
  uint32_t crc = 0;
  for (const std::string& path : {ckpt, data}) {
    std::ifstream in(path, std::ios::binary);
    std::vector<char> chunk(1 << 20);
    while (in.read(chunk.data(), static_cast<std::streamsize>(chunk.size())) || in.gcount() > 0)
      crc = Crc32(chunk.data(), static_cast<size_t>(in.gcount()), crc);
    if (in.bad()) throw std::runtime_error("cannot read " + path);
  }
  char hex[9];
  std::snprintf(hex, sizeof hex, "%08x", crc);
  p.checksum = hex;
  return p;
}

float LifeRewardScale(const mtq::config::SingleLifeConfig& sl, const mtq::ckpt::Checkpoint& prior) {
  const float trained = mtq::rl::TrainedRewardScale(prior);
  if (sl.has_reward_scale() && sl.reward_scale() != trained)
    throw std::invalid_argument(
        "single_life.reward_scale " + std::to_string(sl.reward_scale()) +
        " is not the prior's (its critic was trained at sac.reward_scale " +
        std::to_string(trained) +
        "): every learner of a life trains at its prior's scale; leave it unset, or "
        "pretrain at this scale");
  return trained;
}

MixedBuffer::MixedBuffer(const mtq::Batch& prior, int64_t prior_keep, int only_task,
                         bool mask_goal) {
  prior_ = BufferPrior(prior, prior_keep, only_task);
  prior_.prior_q.clear();
  if (mask_goal) mtq::MaskGoals(&prior_);
  online_.size = 0;
}

void MixedBuffer::Add(const float* obs, const float* act, float reward, const float* next_obs,
                      bool terminal, int task) {
  online_.obs.insert(online_.obs.end(), obs, obs + kObsDim);
  online_.next_obs.insert(online_.next_obs.end(), next_obs, next_obs + kObsDim);
  online_.action.insert(online_.action.end(), act, act + kActDim);
  online_.reward.push_back(reward);
  online_.terminal.push_back(terminal ? 1 : 0);
  online_.task.push_back(task);
  ++online_.size;
}

void MixedBuffer::SetLifeTask(int task) {
  own_prior_ = OfTask(prior_, task);
  other_prior_ = OfOtherTasks(prior_, task);
}

void MixedBuffer::SampleOwnShare(int n, float own_share, uint64_t* rng, mtq::Batch* out) const {
  out->Resize(n);
  out->prior_q.clear();
  const uint64_t own_total = own_prior_.size() + static_cast<uint64_t>(online_.size);
  for (int j = 0; j < n; ++j) {
    const bool from_own = other_prior_.empty() || (own_total > 0 && Uniform(rng) < own_share);
    if (!from_own) {
      CopyItem(prior_, other_prior_[Next(rng) % other_prior_.size()], out, j);
      continue;
    }
    if (own_total == 0) throw std::logic_error("MixedBuffer::SampleOwnShare on an empty buffer");
    const uint64_t k = Next(rng) % own_total;
    if (k < own_prior_.size())
      CopyItem(prior_, own_prior_[k], out, j);
    else
      CopyItem(online_, static_cast<int64_t>(k - own_prior_.size()), out, j);
  }
}

void MixedBuffer::Sample(int n, uint64_t* rng, mtq::Batch* out, bool online_only) const {
  out->Resize(n);
  out->prior_q.clear();
  const uint64_t np = online_only ? 0 : static_cast<uint64_t>(prior_.size);
  const uint64_t total = np + static_cast<uint64_t>(online_.size);
  if (total == 0) throw std::logic_error("MixedBuffer::Sample on an empty buffer");
  for (int j = 0; j < n; ++j) {
    const uint64_t k = Next(rng) % total;
    if (k < np)
      CopyItem(prior_, static_cast<int64_t>(k), out, j);
    else
      CopyItem(online_, static_cast<int64_t>(k - np), out, j);
  }
}

tasks::TaskOptions LifeTaskOptions(const config::RunConfig& cfg) {
  tasks::TaskOptions options = tasks::OptionsFromConfig(cfg.env());
  options.stream = tasks::LayoutStream::kLife;  // layouts no training or evaluation draws
  tasks::ApplyNovelty(cfg.single_life().novelty(), &options);
  options.max_episode_steps =
      static_cast<int>(std::min<uint64_t>(cfg.single_life().max_steps(), INT_MAX));
  return options;
}

namespace {

// One life: its world, its learner and, for the QWALE methods, the frozen
// critic, the discriminator and D's prior, built from the options in the
// order of the steps below; Run() then lives it.
class Life {
 public:
  explicit Life(const LifeOptions& o);
  storage::LifeResult Run();

 private:
  void MakeWorld();
  void MakeLearner();
  void MakeDiscriminator();
  // The learning after one env step: store it, update D, update the SAC.
  void Learn(const tasks::Observation& obs, const tasks::Action& act, float reward,
             const tasks::Observation& next, StepTrace* tr);
  void UpdateDiscriminator(const tasks::Observation& obs, const tasks::Action& act,
                           const tasks::Observation& next, StepTrace* tr);
  void UpdateSac(StepTrace* tr);

  const LifeOptions& o_;
  const SL& sl_;
  const bool trains_, qwale_;
  const rl::EnvReward env_reward_;
  const bool shared_;  // the life task's share of D's prior samples and SAC batches (< 0: uniform)
  const float own_share_;
  const std::chrono::steady_clock::time_point t0_;  // wall_s counts the setup too
  int only_task_ = -1;  // QWALE single-task: the life task's prior alone
  std::unique_ptr<tasks::Task> task_;
  int tid_ = 0;
  storage::LifeResult res_;
  float reward_scale_ = 1;
  config::SacConfig sac_cfg_;
  std::unique_ptr<rl::MtSac> sac_, frozen_;
  std::unique_ptr<rl::Policy> policy_;
  std::unique_ptr<MixedBuffer> buffer_;
  std::unique_ptr<rl::Discriminator> disc_;
  // D's prior samples: the life task's and the others', drawn own_share : 1 - own_share
  // (shared), else all of them as one (disc_own_, share 1).
  Batch disc_own_, disc_other_;
  rl::TaskQNormaliser qnorm_;
  std::mt19937_64 act_rng_;
  uint64_t sample_rng_;
  Batch sac_batch_, dp_batch_, do_batch_, latest_;
  std::vector<float> q1_;
};

Life::Life(const LifeOptions& o)
    : o_(o),
      sl_(o.config.single_life()),
      trains_(o.method != SL::MT_SAC_FROZEN),
      qwale_(storage::UsesDiscriminator(o.method)),
      env_reward_(rl::EnvRewardOf(o.method, sl_)),
      shared_(sl_.own_task_share() >= 0 && o.method != SL::QWALE_SINGLE_TASK),
      own_share_(shared_ ? sl_.own_task_share() : 1.f),
      t0_(std::chrono::steady_clock::now()),
      sample_rng_(o.seed * 104729 + 5) {
  if (!o.prior) throw std::invalid_argument("RunLife: no prior");
  MakeWorld();
  MakeLearner();
  if (qwale_) MakeDiscriminator();
  if (trains_ && buffer_->prior_size() == 0 && sl_.learning_starts() == 0)
    throw std::runtime_error("empty SAC buffer");
  // A salt (frozen lives only) moves the action noise off the screen's stream.
  const uint64_t salt = o.method == SL::MT_SAC_FROZEN ? sl_.frozen_action_salt() : 0;
  res_.action_salt = salt;
  act_rng_.seed(o.seed * 7919 + 17 + salt * 0x9E3779B97F4A7C15ull);
  latest_.Resize(1);
}

// The task in its novel layout and the row's header.
void Life::MakeWorld() {
  const auto& cfg = o_.config;
  tasks::TaskOptions topt = LifeTaskOptions(cfg);
  topt.mask_goal = o_.mask_goal;
  task_ = tasks::MakeTask(o_.task, topt);
  tid_ = task_->id();
  if (tid_ >= static_cast<int>(cfg.sac().num_tasks()))
    throw std::invalid_argument("task " + o_.task + " (id " + std::to_string(tid_) +
                                ") outside the prior's num_tasks");
  task_->Reset(o_.seed);
  if (o_.method == SL::QWALE_SINGLE_TASK) only_task_ = tid_;
  res_ = storage::BeginLife(*task_, o_.method, o_.mask_goal, o_.seed, sl_.novelty());
  reward_scale_ = LifeRewardScale(sl_, o_.prior->checkpoint);
  res_.reward_scale = reward_scale_;
  res_.reward = storage::RewardName(o_.method, sl_.add_env_reward());
  res_.max_steps = sl_.max_steps();
  res_.prior = o_.prior->checksum;
  res_.precision = nn::GemmPrecision(nn::CurrentGemmBackend());
}

// The SAC from the prior, its acting policy, and its buffer.
void Life::MakeLearner() {
  sac_cfg_ = rl::WithArchitectureOf(o_.prior->checkpoint, o_.config.sac());
  // QWALE's rewards come scaled from RelabelRewards; fine-tune's SAC scales r_env itself.
  config::SacConfig learner_cfg = sac_cfg_;
  learner_cfg.set_reward_scale(reward_scale_);
  sac_ = std::make_unique<rl::MtSac>(
      qwale_ ? rl::SacConfigForRelabelledRewards(sac_cfg_) : learner_cfg, o_.seed * 2 + 1);
  sac_->Load(o_.prior->checkpoint);
  sac_->set_threads(static_cast<int>(sl_.threads()));
  policy_ = std::make_unique<rl::Policy>(rl::Policy::FromParams(sac_->ExportPolicy()));
  buffer_ = std::make_unique<MixedBuffer>(
      o_.prior->data, static_cast<int64_t>(sl_.prior_transitions()), only_task_, o_.mask_goal);
  if (shared_) buffer_->SetLifeTask(tid_);
}

// The frozen critic, the discriminator and its prior with each sample's Q
// normalised in its task's range, as the distributed discriminator does
// (discriminator_service.cc).
void Life::MakeDiscriminator() {
  if (!o_.prior->has_q)
    throw std::runtime_error(std::string(storage::MethodName(o_.method)) +
                             " needs a prior with the frozen critic's Q and its range (an "
                             "mtq-prior export), not a plain replay export");
  frozen_ = std::make_unique<rl::MtSac>(sac_cfg_, o_.seed * 2 + 2);
  frozen_->Load(o_.prior->checkpoint);
  disc_ = std::make_unique<rl::Discriminator>(o_.config.discriminator(), o_.seed * 2 + 3);
  Batch disc_prior = Subset(o_.prior->data, OfTask(o_.prior->data, only_task_));
  if (o_.mask_goal) MaskGoals(&disc_prior);
  if (disc_prior.size == 0) throw std::runtime_error("no prior data for the discriminator");
  disc_prior.prior_q =
      rl::PriorRawQ(disc_prior, *frozen_, o_.mask_goal, o_.prior->q_min, o_.prior->q_max);
  qnorm_ = rl::TaskQNormaliser::Fit(disc_prior.prior_q.data(), disc_prior.task.data(),
                                    disc_prior.prior_q.size());
  qnorm_.Apply(&disc_prior);
  // The ablation: D's prior samples weighted by their task alone.
  if (o_.method == SL::MT_QWALE_UNIFORM_WEIGHTS) disc_prior.prior_q.clear();
  if (shared_) {
    disc_own_ = Subset(disc_prior, OfTask(disc_prior, tid_));
    disc_other_ = Subset(disc_prior, OfOtherTasks(disc_prior, tid_));
  } else {
    disc_own_ = std::move(disc_prior);
  }
}

storage::LifeResult Life::Run() {
  const uint32_t stride = std::max<uint32_t>(1, sl_.trajectory_stride());
  tasks::Observation obs = task_->observation();
  uint64_t step = 0;
  while (step < sl_.max_steps()) {
    // Act with the policy after the last update (lockstep).
    const auto a = policy_->Act(obs.data(), tid_, /*deterministic=*/false, act_rng_);
    const tasks::Action act{a[0], a[1], a[2], a[3]};
    const tasks::StepResult r = task_->Step(act);
    ++step;
    const tasks::Observation& next = task_->observation();
    if (step % stride == 0) storage::RecordTcp(*task_, &res_);
    if (r.success) {
      res_.success = true;
      break;
    }
    if (r.unstable) {
      res_.unstable = true;
      break;
    }
    if (r.truncated) break;

    StepTrace tr;
    if (o_.trace) {
      tr.step = step;
      CopyStep(obs, act, next, tid_, &latest_);
      tr.transition = &latest_;
    }
    if (trains_) Learn(obs, act, r.reward, next, &tr);
    if (o_.trace) {
      tr.learner = sac_.get();
      tr.buffer = buffer_.get();
      o_.trace(tr);
    }
    obs = next;
    if (o_.progress && o_.progress_every > 0 && step % o_.progress_every == 0)
      o_.progress(step, res_.sac_updates);
  }
  if (step % stride != 0) storage::RecordTcp(*task_, &res_);
  res_.steps = step;
  res_.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  return res_;
}

void Life::Learn(const tasks::Observation& obs, const tasks::Action& act, float reward,
                 const tasks::Observation& next, StepTrace* tr) {
  const uint64_t n_online = static_cast<uint64_t>(buffer_->online_size()) + 1;
  const bool biased =
      sl_.biased_update_interval() > 0 && n_online % sl_.biased_update_interval() == 0;
  buffer_->Add(obs.data(), act.data(), reward, next.data(), biased, tid_);
  if (qwale_ &&
      buffer_->online_size() >= static_cast<int64_t>(o_.config.discriminator().min_online()))
    UpdateDiscriminator(obs, act, next, tr);
  if (buffer_->online_size() >= static_cast<int64_t>(sl_.learning_starts())) UpdateSac(tr);
}

// One update of D on a prior and an online batch, weighted relative to the
// frozen prior critic's Q1 of the latest transition (as D sees it), in the
// life task's range.
void Life::UpdateDiscriminator(const tasks::Observation& obs, const tasks::Action& act,
                               const tasks::Observation& next, StepTrace* tr) {
  CopyStep(obs, act, next, tid_, &latest_);
  frozen_->CriticQ1(latest_, &q1_);
  const float baseline = qnorm_(tid_, q1_[0]);
  const int dbatch = static_cast<int>(o_.config.discriminator().batch_size());
  SampleShared(disc_own_, disc_other_, own_share_, dbatch, &sample_rng_, &dp_batch_);
  buffer_->Sample(dbatch, &sample_rng_, &do_batch_, /*online_only=*/true);
  if (o_.trace) tr->disc_before = disc_->Export();
  res_.last_disc_loss = disc_->Update(dp_batch_, do_batch_, baseline, tid_);
  ++res_.disc_updates;
  if (o_.trace) {
    tr->disc_updated = true;
    tr->baseline = baseline;
    tr->disc_prior = &dp_batch_;
    tr->disc_online = &do_batch_;
    tr->disc_loss = res_.last_disc_loss;
    tr->disc = disc_.get();
  }
}

// One SAC update on a batch of the buffer, relabelled by D for QWALE; the
// acting policy follows every lockstep_k updates.
void Life::UpdateSac(StepTrace* tr) {
  const int batch = static_cast<int>(o_.config.sac().batch_size());
  if (shared_)
    buffer_->SampleOwnShare(batch, own_share_, &sample_rng_, &sac_batch_);
  else
    buffer_->Sample(batch, &sample_rng_, &sac_batch_);
  if (o_.trace) tr->sac_sampled = sac_batch_;
  if (qwale_) disc_->RelabelRewards(&sac_batch_, reward_scale_, env_reward_);
  float sum = 0;
  for (float x : sac_batch_.reward) sum += x;
  res_.mean_train_reward = sum / std::max(1, sac_batch_.size);
  sac_->UpdateInPlace(sac_batch_);
  ++res_.sac_updates;
  const uint32_t k = std::max<uint32_t>(1, sl_.lockstep_k());
  if (res_.sac_updates % k == 0) *policy_ = rl::Policy::FromParams(sac_->ExportPolicy());
  tr->sac_updated = true;
  tr->sac_batch = &sac_batch_;
}

}  // namespace

storage::LifeResult RunLife(const LifeOptions& o) { return Life(o).Run(); }

}  // namespace mtq::single_life
