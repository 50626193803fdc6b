#include "discriminator_service/discriminator_service.h"

#include <spdlog/spdlog.h>

#include <filesystem>

#include "core/json.h"
#include "core/wire_codec.h"

namespace mtq::qwale {

namespace fs = std::filesystem;

DiscriminatorService::DiscriminatorService(ProcessContext& ctx)
    : ctx_(ctx),
      who_{ctx.config().run_id(), "discriminator", ctx.id()},
      metrics_(ctx.run_dir(), "discriminator", ctx.id()) {
  const auto& cfg = ctx.config();
  disc_ = std::make_unique<Discriminator>(cfg.discriminator(), cfg.seed() + 29);
  participant_ = std::make_unique<dds::Participant>(cfg.dds());
  writer_ = std::make_unique<dds::Writer<wire::WeightsPubSubType>>(
      *participant_, dds::kDiscriminatorTopic, "discriminator_writer");
  const uint32_t b = cfg.discriminator().batch_size();
  prior_ = std::make_unique<dds::SampleClient>(*participant_, who_, "prior", b, 2);
  online_ = std::make_unique<dds::SampleClient>(*participant_, who_, "online", b, 2);
  prior_->set_num_tasks(static_cast<int>(cfg.sac().num_tasks()));
  online_->set_num_tasks(static_cast<int>(cfg.sac().num_tasks()));
  seq_ = RestartSafeSeqBase();
  status_ = std::make_unique<dds::StatusReporter>(*participant_, who_, [this] { return Counters(); });
}

DiscriminatorService::~DiscriminatorService() { status_.reset(); }

std::string DiscriminatorService::Counters() const {
  return JsonObject()
      .Add("updates", updates_.load())
      .Add("version", version_.load())
      .Add("loss", last_loss_.load())
      .Add("prior_batches", prior_->received())
      .Add("online_batches", online_->received())
      .AddRaw("dropped_prior", prior_->drops().ToJson())
      .AddRaw("dropped_online", online_->drops().ToJson())
      .str();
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
  while (!StopRequested()) {
    if (!have_prior) {
      have_prior = prior_->Next(&prior, std::chrono::milliseconds(200));
      if (!have_prior) continue;
    }
    if (!online_->Next(&online, std::chrono::milliseconds(200))) continue;
    if (static_cast<uint32_t>(online.size) < std::min(dc.min_online(), dc.batch_size())) continue;
    // Without a frozen critic here, q from the dataset and baseline 0: the
    // single-life runner supplies b from the prior critic.
    if (prior.prior_q.empty()) prior.prior_q.assign(prior.size, 0.f);
    const float loss = disc_->Update(prior, online, 0.f, dc.life_task());
    last_loss_ = loss;
    have_prior = false;
    const uint64_t n = ++updates_;
    if (n % dc.publish_every_updates() == 0) Publish();
    if (n % 50 == 0) {
      metrics_.Write(JsonObject().Add("t", dds::NowNs() * 1e-9).Add("updates", n).Add("loss", loss)
                         .Add("version", version_.load()).str());
    }
  }
  status_->SetState("stopping");
  return 0;
}

}  // namespace mtq::qwale
