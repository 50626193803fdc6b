#include "learner/learner_service.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "core/config.h"
#include "core/json.h"
#include "core/nn/gemm.h"
#include "core/nn/serialize.h"
#include "core/wire_codec.h"

namespace mtq::learner {

namespace fs = std::filesystem;

namespace {

// learner.gemm: the backend of every product of this process; auto times
// them on the update's own layers.
void ChooseGemm(const ProcessContext& ctx, const rl::MtSac& sac) {
  const auto& cfg = ctx.config();
  const std::string& name = cfg.learner().gemm();
  nn::GemmBackend backend = nn::GemmBackend::kEigen;
  if (name == "auto") {
    const nn::GemmChoice c =
        nn::FastestGemm(sac.LayerSizes(), static_cast<int>(cfg.sac().batch_size()));
    backend = c.backend;
    spdlog::info("gemm: {} (auto, the fastest {})", nn::GemmBackendName(backend), c.why);
  } else if (name == "bf16-where-available") {
    std::string why;
    nn::GemmForPrecision("auto", &backend, &why);
    spdlog::info("gemm: {} (bf16-where-available: {})", nn::GemmBackendName(backend), why);
  } else if (!nn::ParseGemmBackend(name, &backend)) {
    ctx.loaded.Fail(
        "learner.gemm",
        "'" + name + "' is not auto, eigen, openblas, blis, onednn-bf16 or bf16-where-available");
  } else if (!nn::GemmAvailable(backend)) {
    ctx.loaded.Fail("learner.gemm",
                    name + " is not available here: " + nn::GemmUnavailableWhy(backend));
  } else {
    spdlog::info("gemm: {} (learner.gemm)", name);
  }
  nn::SetGemmBackend(backend);
}

}  // namespace

LearnerService::LearnerService(ProcessContext& ctx, std::unique_ptr<BatchSource> samples)
    : ctx_(ctx),
      who_{ctx.config().run_id(), "learner", ctx.id()},
      checkpointer_((fs::path(ctx.run_dir()) / "checkpoints").string(),
                    static_cast<int>(ctx.config().learner().keep_checkpoints())),
      metrics_(ctx.run_dir(), "learner", ctx.id()) {
  MakeSac(ctx);
  ResumeOrInitialise(ctx);
  updates_ = sac_->update_step();
  participant_ = std::make_unique<dds::Participant>(ctx.config().dds());
  policy_writer_ = std::make_unique<dds::Writer<wire::WeightsPubSubType>>(
      *participant_, dds::kPolicyTopic, "policy_writer");
  MakeSampleSource(ctx, std::move(samples));
  SetPhase(sac_->update_step());
  if (ctx.config().learner().qwale_reward()) MakeDiscriminatorReader(ctx);
  weights_seq_ = RestartSafeSeqBase();
  status_ =
      std::make_unique<dds::StatusReporter>(*participant_, who_, [this] { return Counters(); });
}

LearnerService::~LearnerService() { status_.reset(); }

// The SAC, on the gemm this machine runs fastest, on learner.threads.
void LearnerService::MakeSac(ProcessContext& ctx) {
  const auto& cfg = ctx.config();
  // On the discriminator's rewards (scaled by single_life.reward_scale), SAC adds no scale of its
  // own.
  sac_ = std::make_unique<rl::MtSac>(
      cfg.learner().qwale_reward() ? rl::SacConfigForRelabelledRewards(cfg.sac()) : cfg.sac(),
      cfg.seed());
  ChooseGemm(ctx, *sac_);
  sac_->set_threads(static_cast<int>(cfg.learner().threads()));
  if (sac_->threads() > 1) spdlog::info("update on {} threads (learner.threads)", sac_->threads());
}

// The newest valid checkpoint of the run folder, else learner.init_checkpoint,
// else a fresh start.
void LearnerService::ResumeOrInitialise(ProcessContext& ctx) {
  const auto& cfg = ctx.config();
  std::string path;
  if (auto c = checkpointer_.LoadLatest(&path)) {
    sac_->Load(*c);
    policy_version_ = c->policy_version();
    // Versions published after that checkpoint may have reached actors: skip past them.
    policy_version_ += cfg.learner().checkpoint_every_updates() /
                           std::max<uint64_t>(1, cfg.learner().publish_every_updates()) +
                       2;
    resumed_from_ = c->update_step();
    spdlog::info("resumed from {}: update step {}, policy version {}", path, c->update_step(),
                 c->policy_version());
  } else if (!cfg.learner().init_checkpoint().empty()) {
    const std::string init = ResolveRepoPath(cfg.learner().init_checkpoint());
    if (!fs::exists(init)) ctx.loaded.Fail("learner.init_checkpoint", "file not found: " + init);
    try {
      sac_->Load(rl::Checkpointer::Read(init));
    } catch (const std::exception& e) {
      ctx.loaded.Fail("learner.init_checkpoint", init + ": " + e.what());
    }
    resumed_from_ = sac_->update_step();
    spdlog::info("no checkpoint in the run folder; initialised from {} (update step {})", init,
                 sac_->update_step());
  } else {
    spdlog::info("no checkpoint in {}; starting fresh",
                 (fs::path(ctx.run_dir()) / "checkpoints").string());
  }
}

// Batches from the replay server's table (or the source a test hands in);
// a learner that draws demonstrations needs the replay's demo table.
void LearnerService::MakeSampleSource(ProcessContext& ctx, std::unique_ptr<BatchSource> samples) {
  const auto& cfg = ctx.config();
  const std::string& table = cfg.learner().sample_table();
  if (table != "online" && table != "mixed" && table != "prior" && table != "uniform") {
    ctx.loaded.Fail("learner.sample_table",
                    "'" + table + "' is not a table (online, mixed, uniform or prior)");
  }
  if (samples != nullptr) {
    samples_ = std::move(samples);
    samples_->set_table(table);
  } else {
    auto client =
        std::make_unique<dds::SampleClient>(*participant_, who_, table, cfg.sac().batch_size(),
                                            static_cast<int>(cfg.learner().prefetch_batches()));
    client->set_num_tasks(static_cast<int>(cfg.sac().num_tasks()));
    samples_ = std::move(client);
  }
  const bool uses_demos = cfg.learner().demo_share() > 0 || cfg.learner().demo_share_final() > 0 ||
                          cfg.learner().bc_warmstart_updates() > 0;
  if (uses_demos && cfg.replay().demo_episodes_per_task() == 0) {
    ctx.loaded.Fail(cfg.learner().bc_warmstart_updates() > 0 ? "learner.bc_warmstart_updates"
                                                             : "learner.demo_share",
                    "draws demonstrations, but replay.demo_episodes_per_task is 0 (no demo table)");
  }
}

// The discriminator this learner relabels with: its weights from
// mtq/discriminator, of this run, its identity and a newer version only.
void LearnerService::MakeDiscriminatorReader(ProcessContext& ctx) {
  const auto& cfg = ctx.config();
  const std::string& table = cfg.learner().sample_table();
  if (RoleCount(cfg.cluster(), "discriminator") == 0 && cfg.cluster().process_size() > 0) {
    ctx.loaded.Fail("learner.qwale_reward", "the cluster has no discriminator process");
  }
  if (table == "prior") {
    ctx.loaded.Fail("learner.qwale_reward",
                    "needs online data: sample_table 'uniform', 'mixed' or 'online'");
  }
  disc_ = std::make_unique<rl::Discriminator>(cfg.discriminator(), cfg.seed() + 31);
  const auto& sl = cfg.single_life();
  env_reward_ = rl::EnvRewardOf(
      sl.methods_size() > 0 ? sl.methods(0) : config::SingleLifeConfig::MT_QWALE, sl);
  disc_reader_ = std::make_unique<dds::Reader<wire::WeightsPubSubType>>(
      *participant_, dds::kDiscriminatorTopic, "discriminator_reader",
      [this](wire::Weights& w, const dds::fdds::SampleInfo& info) {
        if (!OfRun(w.header(), who_.run_id, &disc_drops_)) return;
        if (!dds::FromItsIdentity(participant_->identities(), w.header(), info, &disc_drops_))
          return;
        if (w.kind() != "discriminator") {
          disc_drops_.Drop("wrong_kind", w.kind());
          return;
        }
        auto params = std::make_unique<nn::NetParams>();
        std::string kind;
        if (!UnpackWeights(w, params.get(), &kind)) {
          disc_drops_.Drop(kind, "version " + std::to_string(w.version()));
          return;
        }
        std::lock_guard<std::mutex> lock(disc_mu_);
        if (w.version() <= pending_disc_version_) {  // versions survive its restarts
          disc_drops_.Drop("stale_version", std::to_string(w.version()));
          return;
        }
        pending_disc_ = std::move(params);
        pending_disc_version_ = w.version();
      });
}

float DemoShare(const config::LearnerConfig& lc, uint64_t update_step) {
  if (update_step < lc.bc_warmstart_updates()) return 1.f;
  const float start = lc.demo_share();
  const float end = lc.demo_share_final() >= 0 ? lc.demo_share_final() : start;
  const uint64_t n = lc.demo_share_decay_updates();
  const uint64_t t = update_step - lc.bc_warmstart_updates();
  if (n == 0 || t >= n) return n == 0 ? start : end;
  return start + (end - start) * static_cast<float>(t) / static_cast<float>(n);
}

void LearnerService::SetPhase(uint64_t step) {
  const auto& lc = ctx_.config().learner();
  const bool warm = step < lc.bc_warmstart_updates();
  const uint32_t batch = ctx_.config().sac().batch_size();
  const auto demo_rows =
      static_cast<uint32_t>(std::lround(DemoShare(lc, step) * static_cast<float>(batch)));
  if (!phase_set_ || warm != warm_start_ || demo_rows != demo_rows_) {
    if (!phase_set_ || warm != warm_start_) {
      spdlog::info("{} from update {}, {} demo rows per batch",
                   warm ? "behaviour-cloning warm start" : "reinforcement learning", step,
                   demo_rows);
    }
    phase_set_ = true;
    warm_start_ = warm;
    demo_rows_ = demo_rows;
    samples_->set_table(warm ? "demo" : lc.sample_table());
    samples_->set_demo_count(demo_rows);
    sac_->set_actor_objective(warm ? rl::ActorObjective::kBehaviourCloning
                                   : rl::ActorObjective::kSac);
  }
}

std::string LearnerService::Counters() const {
  return JsonText(Json{{"update_step", updates_.load()},
                       {"policy_version", policy_version_.load()},
                       {"resumed_from", resumed_from_.load()},
                       {"updates_per_s", updates_per_s_.load()},
                       {"rollbacks", rollbacks_.load()},
                       {"gemm", nn::GemmBackendName(nn::CurrentGemmBackend())},
                       {"threads", sac_->threads()},
                       {"batches_received", samples_->received()},
                       {"sample_waits", samples_->waits()},
                       {"dropped", samples_->DropsJson()},
                       {"discriminator_version", disc_version_.load()},
                       {"discriminator_waits", disc_waits_.load()},
                       {"mean_train_reward", mean_train_reward_.load()},
                       {"dropped_discriminator", disc_drops_.ToJson()}});
}

bool LearnerService::RefreshDiscriminator() {
  std::unique_ptr<nn::NetParams> params;
  uint64_t version = 0;
  {
    std::lock_guard<std::mutex> lock(disc_mu_);
    params = std::move(pending_disc_);
    version = pending_disc_version_;
  }
  if (params != nullptr) {
    try {
      disc_->Import(*params);
      if (disc_version_.load() == 0)
        spdlog::info("first discriminator received: version {}", version);
      disc_version_ = version;
    } catch (const std::exception& e) {
      disc_drops_.Drop("bad_params", e.what());
    }
  }
  return disc_version_.load() > 0;
}

void LearnerService::PublishPolicy() {
  const nn::NetParams policy = sac_->ExportPolicy();
  if (!nn::AllFinite(policy)) {
    RollBack("policy weights");
    return;
  }
  wire::Weights w;
  const uint64_t version = ++policy_version_;
  dds::FillHeader(who_, ++weights_seq_, version, &w.header());
  PackWeights(policy, "actor", version, &w);
  policy_writer_->Write(w);
}

void LearnerService::RollBack(const std::string& what) {
  ++rollbacks_;
  const uint64_t at = sac_->update_step(), version = policy_version_.load();
  MakeSac(ctx_);
  ResumeOrInitialise(ctx_);
  policy_version_ = std::max(version, policy_version_.load());  // versions only rise
  phase_set_ = false;
  SetPhase(sac_->update_step());
  spdlog::error("update {} left the {} non-finite; rolled back to update {} (rollback {})", at,
                what, sac_->update_step(), rollbacks_.load());
}

void LearnerService::SaveCheckpoint(const char* why) {
  ckpt::Checkpoint c;
  sac_->Save(&c);
  c.set_update_step(sac_->update_step());
  c.set_policy_version(policy_version_.load());
  (*c.mutable_meta())["run_id"] = who_.run_id;
  const std::string path = checkpointer_.Save(c);
  spdlog::info("checkpoint ({}) at update {}: {}", why, sac_->update_step(), path);
}

void LearnerService::WriteMetrics(const rl::UpdateStats& s, double updates_per_s) {
  const std::string json =
      JsonText(Json{{"t", dds::NowNs() * 1e-9},
                    {"update_step", sac_->update_step()},
                    {"updates_since_start", sac_->update_step() - resumed_from_.load()},
                    {"policy_version", policy_version_.load()},
                    {"critic_loss", s.critic_loss},
                    {"actor_loss", s.actor_loss},
                    {"alpha_loss", s.alpha_loss},
                    {"value_loss", s.value_loss},
                    {"mean_q", s.mean_q},
                    {"entropy", s.mean_entropy},
                    {"bc_loss", s.bc_loss},
                    {"bc_filtered", s.bc_filtered},
                    {"demo_rows", demo_rows_},
                    {"warm_start", warm_start_},
                    {"alpha", s.alpha},
                    {"updates_per_s", updates_per_s},
                    {"sample_waits", samples_->waits()},
                    {"discriminator_version", disc_version_.load()},
                    {"mean_train_reward", mean_train_reward_.load()}});
  metrics_.Write(json);
}

int LearnerService::Run() {
  const auto& lc = ctx_.config().learner();
  PublishPolicy();  // actors get a policy (the resumed one) at once
  status_->SetState("ready");
  auto last_ckpt = std::chrono::steady_clock::now();
  auto window_t0 = last_ckpt;
  uint64_t window_n0 = sac_->update_step();
  Batch batch;
  rl::UpdateStats stats;
  // Checked before the first update: a learner restarted on a finished run
  // (the next leg of a demo, a protocol rerun) must not run past it.
  bool done = lc.max_updates() > 0 && sac_->update_step() >= lc.max_updates();
  if (done) {
    status_->SetState("done");
    spdlog::info("max_updates {} already reached at update {}", lc.max_updates(),
                 sac_->update_step());
  }
  while (!Stopping()) {
    if (done) {
      SleepOrStop(100);
      continue;
    }
    if (!samples_->Next(&batch, std::chrono::milliseconds(200))) continue;
    if (batch.size == 0) continue;
    if (disc_ != nullptr) {
      if (!RefreshDiscriminator()) {
        ++disc_waits_;
        SleepOrStop(20);
        continue;
      }
      disc_->RelabelRewards(&batch, ctx_.config().single_life().reward_scale(), env_reward_);
      double sum = 0;
      for (float r : batch.reward) sum += r;
      mean_train_reward_ = sum / batch.size;
    }
    stats = sac_->Update(batch);
    if (!std::isfinite(stats.critic_loss) || !std::isfinite(stats.actor_loss) ||
        !std::isfinite(stats.alpha_loss)) {
      RollBack("losses");  // a value overflow the batch checks let through, or divergence
      continue;
    }
    updates_ = sac_->update_step();
    const uint64_t step = sac_->update_step();
    SetPhase(step);
    if (step % lc.publish_every_updates() == 0) PublishPolicy();
    const auto now = std::chrono::steady_clock::now();
    if (step % 100 == 0) {
      const double dt = std::chrono::duration<double>(now - window_t0).count();
      updates_per_s_ = dt > 0 ? (step - window_n0) / dt : 0;
      window_t0 = now;
      window_n0 = step;
      WriteMetrics(stats, updates_per_s_.load());
    }
    if (step % lc.checkpoint_every_updates() == 0 ||
        std::chrono::duration<double>(now - last_ckpt).count() > lc.checkpoint_every_seconds()) {
      SaveCheckpoint("periodic");
      last_ckpt = now;
    }
    if (lc.max_updates() > 0 && step >= lc.max_updates()) {
      PublishPolicy();
      SaveCheckpoint("max_updates");
      status_->SetState("done");
      spdlog::info("reached max_updates {}", lc.max_updates());
      done = true;
    }
  }
  status_->SetState("stopping");
  if (!done) {
    SaveCheckpoint("shutdown");
  }
  return 0;
}

}  // namespace mtq::learner
