#include "discriminator_service/discriminator_service.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <thread>

#include <spdlog/spdlog.h>

#include "core/config.h"
#include "core/json.h"
#include "core/wire_codec.h"
#include "rl/checkpointer.h"
#include "storage/dataset.h"

namespace mtq::discriminator {

namespace fs = std::filesystem;

DiscriminatorService::DiscriminatorService(ProcessContext& ctx, std::unique_ptr<BatchSource> prior,
                                           std::unique_ptr<BatchSource> online)
    : ctx_(ctx),
      who_{ctx.config().run_id(), "discriminator", ctx.id()},
      metrics_(ctx.run_dir(), "discriminator", ctx.id()) {
  const auto& cfg = ctx.config();
  disc_ = std::make_unique<rl::Discriminator>(cfg.discriminator(), cfg.seed() + 29);
  participant_ = std::make_unique<dds::Participant>(cfg.dds());
  writer_ = std::make_unique<dds::Writer<wire::WeightsPubSubType>>(
      *participant_, dds::kDiscriminatorTopic, "discriminator_writer");
  const uint32_t b = cfg.discriminator().batch_size();
  const auto source = [&](std::unique_ptr<BatchSource> given,
                          const char* table) -> std::unique_ptr<BatchSource> {
    if (given != nullptr) {
      given->set_table(table);
      return given;
    }
    auto client = std::make_unique<dds::SampleClient>(*participant_, who_, table, b, 2);
    client->set_num_tasks(static_cast<int>(cfg.sac().num_tasks()));
    return client;
  };
  prior_ = source(std::move(prior), "prior");
  online_ = source(std::move(online), "online");
  seq_ = RestartSafeSeqBase();
  version_ = seq_;  // receivers keep the newest version across our restarts
  if (!cfg.discriminator().prior_checkpoint().empty()) {
    const std::string ckpt = ResolveRepoPath(cfg.discriminator().prior_checkpoint());
    const std::string data = ResolveRepoPath(cfg.replay().prior_dataset());
    if (!fs::exists(ckpt))
      ctx.loaded.Fail("discriminator.prior_checkpoint", "file not found: " + ckpt);
    if (cfg.replay().prior_dataset().empty() || !fs::exists(data)) {
      ctx.loaded.Fail("replay.prior_dataset",
                      "discriminator.prior_checkpoint needs the prior dataset (its Q range): '" +
                          data + "' not found");
    }
    try {
      const ckpt::Checkpoint prior_ckpt = rl::Checkpointer::Read(ckpt);
      frozen_ = std::make_unique<rl::MtSac>(rl::WithArchitectureOf(prior_ckpt, cfg.sac()),
                                            cfg.seed() + 37);
      frozen_->Load(prior_ckpt);
      storage::Dataset prior = storage::ReadDataset(data);
      if (!storage::PriorQRange(prior.meta, &norm_.lo, &norm_.hi)) {
        throw std::runtime_error(data + " has no Q range");
      }
      // Per-task ranges over the whole prior, on what D sees (masked lives:
      // the masked states, as the replay server serves them).
      masked_ = cfg.env().mask_goal();
      if (masked_) MaskGoals(&prior.data);
      const std::vector<float> raw =
          rl::PriorRawQ(prior.data, *frozen_, masked_, norm_.lo, norm_.hi);
      qnorm_ = rl::TaskQNormaliser::Fit(raw.data(), prior.data.task.data(), raw.size());
    } catch (const std::exception& e) {
      ctx.loaded.Fail("discriminator.prior_checkpoint", e.what());
    }
    latest_.Resize(1);
    spdlog::info("frozen prior critic from {}; Q range [{}, {}]", ckpt, norm_.lo, norm_.hi);
    transitions_ = std::make_unique<dds::Reader<wire::TransitionBatchPubSubType>>(
        *participant_, dds::kLifeTransitionsTopic, "transitions_reader",
        [this](wire::TransitionBatch& w, const dds::fdds::SampleInfo& info) {
          if (dds::FromItsIdentity(participant_->identities(), w.header(), info,
                                   &transition_drops_))
            OnTransitions(w);
        });
  }
  status_ =
      std::make_unique<dds::StatusReporter>(*participant_, who_, [this] { return Counters(); });
}

DiscriminatorService::~DiscriminatorService() { status_.reset(); }

std::string DiscriminatorService::Counters() const {
  return JsonText(Json{{"updates", updates_.load()},
                       {"version", version_.load()},
                       {"loss", last_loss_.load()},
                       {"prior_batches", prior_->received()},
                       {"online_batches", online_->received()},
                       {"dropped_prior", prior_->DropsJson()},
                       {"dropped_online", online_->DropsJson()},
                       {"online_seen", online_seen_.load()},
                       {"baseline", last_baseline_.load()},
                       {"dropped_transitions", transition_drops_.ToJson()}});
}

void DiscriminatorService::OnTransitions(wire::TransitionBatch& w) {
  if (!OfRun(w.header(), who_.run_id, &transition_drops_)) return;
  Batch b;
  std::string kind, detail;
  if (!BatchFromWire(w, &b, &kind, &detail) ||
      !BatchValuesValid(b, static_cast<int>(ctx_.config().sac().num_tasks()), &kind, &detail)) {
    transition_drops_.Drop(kind, detail);
    return;
  }
  const int life_task = ctx_.config().discriminator().life_task();
  std::lock_guard<std::mutex> lock(latest_mu_);
  const uint64_t first = w.first_transition_seq();
  uint64_t& next_seq = next_seq_[w.header().sender_id()];
  for (int i = 0; i < b.size; ++i) {
    if (first + i < next_seq) continue;  // seen already
    if (life_task >= 0 && b.task[i] != life_task) continue;
    std::copy_n(&b.obs[i * kObsDim], kObsDim, latest_.obs.begin());
    std::copy_n(&b.next_obs[i * kObsDim], kObsDim, latest_.next_obs.begin());
    std::copy_n(&b.action[i * kActDim], kActDim, latest_.action.begin());
    latest_.task[0] = b.task[i];
    have_latest_ = true;
    ++online_seen_;
  }
  next_seq = std::max<uint64_t>(next_seq, first + b.size);
}

float DiscriminatorService::Baseline() {
  if (frozen_ == nullptr) return 0.f;
  {
    std::lock_guard<std::mutex> lock(latest_mu_);
    if (!have_latest_) return 0.f;
    baseline_input_ = latest_;  // same sizes every time: no allocation after the first
  }
  frozen_->CriticQ1(baseline_input_, &q1_);
  const float b = qnorm_(baseline_input_.task[0], q1_[0]);  // in the life task's range
  last_baseline_ = b;
  return b;
}

void DiscriminatorService::Publish() {
  wire::Weights w;
  const uint64_t version = ++version_;
  dds::FillHeader(who_, ++seq_, version, &w.header());
  PackWeights(disc_->Export(), "discriminator", version, &w);
  writer_->Write(w);
}

int DiscriminatorService::Run() {
  const auto& dc = ctx_.config().discriminator();
  status_->SetState("ready");
  Batch prior, online;
  bool have_prior = false;
  using Clock = std::chrono::steady_clock;
  // The pace cap applies outside a single life only: in one, the online
  // transitions pace the updates (below), as in lockstep. Rates under 1e-3
  // are read as 1e-3, so the period fits a duration.
  const bool paced = frozen_ == nullptr && dc.max_updates_per_s() > 0;
  const auto period =
      paced ? std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                  1.0 / std::max(1e-3, static_cast<double>(dc.max_updates_per_s()))))
            : Clock::duration::zero();
  Clock::time_point next_update = Clock::now();
  while (!Stopping()) {
    if (paced && Clock::now() < next_update) {
      // Short waits exactly, long ones in 50 ms steps that notice a stop.
      if (next_update - Clock::now() > std::chrono::milliseconds(50)) {
        SleepOrStop(50);
        continue;
      }
      std::this_thread::sleep_until(next_update);
    }
    // The single life: from min_online on, one update per online transition
    // (as in lockstep), not as fast as the core allows.
    if (frozen_ != nullptr && (online_seen_.load() < dc.min_online() ||
                               life_updates_ > online_seen_.load() - dc.min_online())) {
      SleepOrStop(2);
      continue;
    }
    if (!have_prior) {
      have_prior = prior_->Next(&prior, std::chrono::milliseconds(200));
      if (!have_prior) continue;
    }
    if (!online_->Next(&online, std::chrono::milliseconds(200))) continue;
    if (static_cast<uint32_t>(online.size) < std::min(dc.min_online(), dc.batch_size())) continue;
    // q from the dataset (recomputed on masked states in masked lives), each
    // in its task's range; b from the frozen critic when there is one, else 0.
    if (frozen_ != nullptr && (masked_ || !prior.prior_q.empty())) {
      prior.prior_q = rl::PriorRawQ(prior, *frozen_, masked_, norm_.lo, norm_.hi);
      qnorm_.Apply(&prior);
    }
    if (prior.prior_q.empty()) prior.prior_q.assign(prior.size, 0.f);
    const float loss = disc_->Update(prior, online, Baseline(), dc.life_task());
    ++life_updates_;
    // Paced from the later of the planned time and now: a stall is not made up in a burst.
    next_update = std::max(next_update, Clock::now() - period) + period;
    last_loss_ = loss;
    have_prior = false;
    const uint64_t n = ++updates_;
    if (n % dc.publish_every_updates() == 0) Publish();
    if (n % 50 == 0) {
      metrics_.Write(JsonText(Json{{"t", dds::NowNs() * 1e-9},
                                   {"updates", n},
                                   {"loss", loss},
                                   {"baseline", last_baseline_.load()},
                                   {"version", version_.load()}}));
    }
  }
  status_->SetState("stopping");
  return 0;
}

}  // namespace mtq::discriminator
