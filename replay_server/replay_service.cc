#include "replay_server/replay_service.h"

#include <cmath>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "core/json.h"
#include "core/run_path.h"
#include "replay_server/request_check.h"
#include "storage/demo_file.h"

namespace mtq::replay {

namespace fs = std::filesystem;

ReplayService::ReplayService(ProcessContext& ctx)
    : ctx_(ctx),
      who_{ctx.config().run_id(), "replay", ctx.id()},
      metrics_(ctx.run_dir(), "replay", ctx.id()) {
  const auto& cfg = ctx.config();
  ReplayStore::Options opts = ReplayStore::FromConfig(
      cfg.replay(), static_cast<int>(cfg.sac().num_tasks()), ctx.run_dir(), cfg.seed() + 17);
  if (!opts.prior_dataset.empty()) {
    opts.prior_dataset = ResolveRepoPath(opts.prior_dataset);
    if (!fs::exists(opts.prior_dataset)) {
      ctx.loaded.Fail("replay.prior_dataset", "file not found: " + opts.prior_dataset);
    }
  }
  opts.mask_prior_goals = cfg.env().mask_goal();  // the actors mask their observations alike
  if (cfg.replay().demo_episodes_per_task() > 0) {
    if (ctx.run_dir().empty())
      ctx.loaded.Fail("replay.demo_episodes_per_task", "needs a run folder");
    opts.demo_dataset = (fs::path(ctx.run_dir()) / "demos.mtqd").string();
    std::vector<std::string> tasks(cfg.env().tasks().begin(), cfg.env().tasks().end());
    if (tasks.empty()) tasks = mtq::tasks::MtQwaleTasks();
    tasks::DemoOptions demo;
    demo.episodes = static_cast<int>(cfg.replay().demo_episodes_per_task());
    demo.action_noise = cfg.replay().demo_action_noise();
    demo.seed = cfg.seed() + 23;
    tasks::TaskOptions topt = tasks::OptionsFromConfig(cfg.env());
    topt.mask_goal = false;  // the experts read the goal; the store masks on load
    const auto made = storage::EnsureDemoFile(opts.demo_dataset, tasks, topt, demo);
    if (made.recorded) {
      spdlog::info("recorded {} demonstration transitions into {}", made.transitions,
                   opts.demo_dataset);
    }
  }
  store_ = std::make_unique<ReplayStore>(opts);
  const ReplayStats s = store_->stats();
  spdlog::info("replay store ready: {} transitions recovered from the WAL, persistence {}",
               s.recovered, s.persist ? "on" : "off");

  participant_ = std::make_unique<dds::Participant>(cfg.dds());
  reply_writer_ = std::make_unique<dds::Writer<wire::SampleReplyPubSubType>>(
      *participant_, dds::kSampleReplyTopic, "sample_reply_writer");
  transitions_reader_ = std::make_unique<dds::Reader<wire::TransitionBatchPubSubType>>(
      *participant_, dds::kTransitionsTopic, "transitions_reader", nullptr);  // polled: InsertLoop
  request_reader_ = std::make_unique<dds::Reader<wire::SampleRequestPubSubType>>(
      *participant_, dds::kSampleRequestTopic, "sample_request_reader",
      [this](wire::SampleRequest& r, const dds::fdds::SampleInfo& info) {
        if (FromThisRun(r.header(), info)) OnRequest(r);
      });
  control_reader_ = std::make_unique<dds::Reader<wire::ControlPubSubType>>(
      *participant_, dds::kControlTopic, "control_reader",
      [this](wire::Control& c, const dds::fdds::SampleInfo& info) {
        if (FromThisRun(c.header(), info)) OnControl(c);
      });
  status_ =
      std::make_unique<dds::StatusReporter>(*participant_, who_, [this] { return Counters(); });
  workers_.emplace_back([this] { InsertLoop(); });
  workers_.emplace_back([this] { ServeLoop(true); });
  workers_.emplace_back([this] { ServeLoop(false); });
}

ReplayService::~ReplayService() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  store_->rate_limiter().Cancel();
  for (auto& t : workers_) t.join();
  status_.reset();
  transitions_reader_.reset();
  request_reader_.reset();
  store_->Shutdown();
}

// Another run's sample is counted foreign_run whoever wrote it; one of this
// run's, identity_mismatch unless its header names its writer's identity.
bool ReplayService::FromThisRun(const wire::MsgHeader& header, const dds::fdds::SampleInfo& info) {
  return OfRun(header, who_.run_id, &drops_) &&
         dds::FromItsIdentity(participant_->identities(), header, info, &drops_);
}

bool ReplayService::ValidateTransitions(const wire::TransitionBatch& w,
                                        const dds::fdds::SampleInfo& info, Batch* b) {
  if (!FromThisRun(w.header(), info)) return false;
  if (w.header().role() != "actor") {
    drops_.Drop("wrong_role", w.header().role());
    return false;
  }
  std::string kind, detail;
  if (!BatchFromWire(w, b, &kind, &detail)) {
    drops_.Drop(kind, detail);
    return false;
  }
  return true;
}

void ReplayService::InsertLoop() {
  wire::TransitionBatch w;
  dds::fdds::SampleInfo info;
  Batch b;
  while (true) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (stopping_) return;
    }
    if (!transitions_reader_->Take(&w, &info)) {
      transitions_reader_->WaitForData(std::chrono::milliseconds(100));
      continue;
    }
    // Malformed batches are dropped at once: they never wait on the limiter.
    if (!ValidateTransitions(w, info, &b)) continue;
    // Backpressure: hold this batch (and so every later one, which waits in
    // the DDS histories and finally blocks the actors) until the limiter
    // lets it in.
    const int64_t n = b.size;
    while (store_->rate_limiter().AwaitCanInsert(n, std::chrono::milliseconds(200)) ==
           RateLimiter::Wait::kTimeout) {
      ++insert_waits_;
    }
    if (store_->rate_limiter().cancelled()) return;
    ++batches_in_;
    // Counts its own drops. On a WAL error the batch is tried again until the
    // disk takes it: meanwhile later batches wait in the DDS histories and
    // flow control holds the actors, rather than the rows being lost.
    while (
        store_
            ->Insert(w.header().sender_id(), w.first_transition_seq(), b, w.incarnation_first_seq())
            .wal_failed) {
      ++wal_retries_;
      std::unique_lock<std::mutex> lock(mu_);
      if (cv_.wait_for(lock, std::chrono::milliseconds(500), [this] { return stopping_; }) ||
          StopRequested()) {
        return;
      }
    }
  }
}

void ReplayService::OnRequest(wire::SampleRequest& r) {
  std::string detail;
  if (const char* fault = SampleRequestFault(r, store_->num_tasks(), &detail)) {
    drops_.Drop(fault, detail);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    // Only the learner's online/mixed draws are held to samples-per-insert;
    // the discriminator and tools are served as data exists.
    const bool limited = r.header().role() == "learner" && RateLimited(*ParseTableKind(r.table()));
    auto& queue = limited ? limited_queue_ : unlimited_queue_;
    // Bounded: a flood of requests drops the oldest waiting ones (their
    // requesters ask again), never the memory.
    if (queue.size() >= kMaxQueuedRequests) {
      drops_.Drop("queue_full", "request " + std::to_string(queue.front().request_id()) + " of " +
                                    queue.front().header().role());
      queue.pop_front();
    }
    queue.push_back(r);
  }
  cv_.notify_all();
}

void ReplayService::OnControl(wire::Control& c) {
  if (!ControlTargets(c, "replay", who_.id)) return;
  if (c.command() == "stop") {
    RequestStop();
  } else if (c.command() == "flush") {
    std::lock_guard<std::mutex> lock(mu_);
    exports_.push_back("");
  } else if (c.command() == "export_prior") {
    // From the network: it may name a file of the run's exports folder only.
    std::string why;
    const std::string path = ExportPathInRunDir(ctx_.run_dir(), c.args(), &why);
    if (path.empty()) {
      spdlog::warn("export_prior to '{}' from {}:{} refused: {}", c.args(), c.header().role(),
                   c.header().sender_id(), why);
      drops_.Drop(PathInsideRunDir(ctx_.run_dir(), c.args(), &why).empty() ? "path_outside_run"
                                                                           : "export_refused",
                  c.args());
      return;
    }
    std::lock_guard<std::mutex> lock(mu_);
    exports_.push_back(path);
  } else {
    drops_.Drop("unknown_command", c.command());
  }
}

void ReplayService::ServeLoop(bool limited) {
  auto& queue = limited ? limited_queue_ : unlimited_queue_;
  Batch b;
  while (true) {
    wire::SampleRequest r;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return stopping_ || !queue.empty(); });
      if (stopping_) return;
      // Taken out while served, so that OnRequest may drop the oldest waiting.
      r = std::move(queue.front());
      queue.pop_front();
    }
    const TableKind kind = *ParseTableKind(r.table());
    bool served = false;
    if (limited) {
      const auto st = store_->AwaitSample(kind, static_cast<int>(r.batch_size()),
                                          std::chrono::milliseconds(200), &b, r.task(),
                                          static_cast<int>(r.demo_count()));
      served = st == ReplayStore::SampleStatus::kOk;
      if (st == ReplayStore::SampleStatus::kCancelled) return;
    } else {
      served = store_->Sample(kind, static_cast<int>(r.batch_size()), &b, r.task(),
                              static_cast<int>(r.demo_count()));
      if (!served) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (!served) {  // not enough data yet: keep the request first in line, try again
      std::lock_guard<std::mutex> lock(mu_);
      queue.push_front(std::move(r));
      continue;
    }
    Reply(r, b);
  }
}

void ReplayService::Reply(const wire::SampleRequest& r, const Batch& b) {
  wire::SampleReply reply;
  reply.requester_role(r.header().role());
  reply.requester_id(r.header().sender_id());
  reply.request_id(r.request_id());
  BatchToWire(b, 0, &reply.batch());
  reply.prior_q().assign(b.prior_q.begin(), b.prior_q.end());
  reply.demo_count(static_cast<uint32_t>(b.demo_count));
  std::lock_guard<std::mutex> lock(reply_mu_);
  dds::FillHeader(who_, ++reply_seq_, 0, &reply.header());
  reply_writer_->Write(reply);
  ++replies_;
}

Json ReplayService::CounterValues() const {
  const ReplayStats s = store_->stats();
  int64_t online = 0, prior = 0;
  for (auto v : s.online_size) online += v;
  for (auto v : s.prior_size) prior += v;
  int64_t demo = 0;
  for (auto v : s.demo_size) demo += v;
  return Json{{"online_size", online},
              {"prior_size", prior},
              {"demo_size", demo},
              {"online_size_per_task", s.online_size},
              {"inserts", s.inserts},
              {"recovered", s.recovered},
              {"samples", s.samples},
              {"replies", replies_.load()},
              {"batches_in", batches_in_.load()},
              {"insert_waits", insert_waits_.load()},
              {"wal_retries", wal_retries_.load()},
              {"actors", s.actors},
              {"dropped", drops_.ToJson()},
              {"store_dropped", s.drops},
              {"seq_accounting", store_->SeqAccounting()}};
}

void ReplayService::WriteMetrics() {
  metrics_.Write(JsonText(Json{{"t", dds::NowNs() * 1e-9}, {"counters", CounterValues()}}));
}

int ReplayService::Run() {
  status_->SetState("ready");
  auto last_metrics = std::chrono::steady_clock::now();
  while (!SleepOrStop(50)) {
    std::deque<std::string> exports;
    {
      std::lock_guard<std::mutex> lock(mu_);
      exports.swap(exports_);
    }
    for (const std::string& target : exports) {
      if (target.empty()) {
        store_->Flush();
        continue;
      }
      const std::string& path = target;  // inside the run folder (OnControl)
      try {
        store_->Flush();
        store_->ExportOnline(path, {{"run_id", who_.run_id}});
        spdlog::info("exported the online tables to {}", path);
      } catch (const std::exception& e) {
        spdlog::error("export to {} failed: {}", path, e.what());
        drops_.Drop("export_refused", e.what());
      }
    }
    if (std::chrono::steady_clock::now() - last_metrics > std::chrono::seconds(1)) {
      WriteMetrics();
      store_->SaveLimiterState();
      last_metrics = std::chrono::steady_clock::now();
    }
  }
  status_->SetState("stopping");
  WriteMetrics();
  store_->Flush();
  return 0;
}

}  // namespace mtq::replay
