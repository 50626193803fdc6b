#include "replay_server/replay_store.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "core/atomic_file.h"
#include "idl/config.pb.h"

namespace mtq::replay {
namespace {

// The first fault (TransitionValueFault) of a row's values, or nullptr.
const char* ValueFault(const TransitionView& t) {
  const char* fault = TransitionValueFault(t.reward);
  if (fault == nullptr) fault = TransitionValueFault(t.prior_q);
  for (auto [p, n] : {std::pair{t.obs, kObsDim}, {t.action, kActDim}, {t.next_obs, kObsDim}}) {
    for (int i = 0; fault == nullptr && i < n; ++i) fault = TransitionValueFault(p[i]);
  }
  return fault;
}

bool ShapeOk(const Batch& b) {
  const size_t n = static_cast<size_t>(b.size);
  return b.obs.size() == n * kObsDim && b.action.size() == n * kActDim && b.reward.size() == n &&
         b.next_obs.size() == n * kObsDim && b.terminal.size() == n && b.task.size() == n &&
         (b.prior_q.empty() || b.prior_q.size() == n);
}

}  // namespace

bool RateLimited(TableKind kind) { return kind != TableKind::kPrior && kind != TableKind::kDemo; }

const char* TableKindName(TableKind kind) {
  switch (kind) {
    case TableKind::kOnline:
      return "online";
    case TableKind::kPrior:
      return "prior";
    case TableKind::kMixed:
      return "mixed";
    case TableKind::kUniform:
      return "uniform";
    case TableKind::kDemo:
      return "demo";
  }
  return "?";
}

std::optional<TableKind> ParseTableKind(std::string_view name) {
  if (name == "online") return TableKind::kOnline;
  if (name == "prior") return TableKind::kPrior;
  if (name == "mixed") return TableKind::kMixed;
  if (name == "uniform") return TableKind::kUniform;
  if (name == "demo") return TableKind::kDemo;
  return std::nullopt;
}

ReplayStore::Options ReplayStore::FromConfig(const mtq::config::ReplayConfig& c, int num_tasks,
                                             const std::string& run_dir, uint64_t seed) {
  Options o;
  o.num_tasks = num_tasks;
  o.capacity_per_task = c.capacity_per_task();
  o.min_size_to_sample = c.min_size_to_sample();
  o.samples_per_insert = c.samples_per_insert();
  o.error_buffer = c.error_buffer();
  o.seed = seed;
  o.max_batch = static_cast<int>(c.max_transitions_per_batch());
  if (c.persist() && !run_dir.empty()) {
    o.wal_dir = (std::filesystem::path(run_dir) / "replay_wal").string();
  }
  o.flush_interval_ms = static_cast<int>(c.flush_interval_ms());
  o.segment_bytes = static_cast<uint64_t>(c.wal_segment_mb()) << 20;
  o.prior_dataset = c.prior_dataset();
  return o;
}

ReplayStore::ReplayStore(Options options)
    : options_(std::move(options)),
      limiter_(options_.samples_per_insert, options_.min_size_to_sample, options_.error_buffer),
      task_rng_(options_.seed),
      selector_(std::make_unique<UniformSelector>(options_.seed ^ 0x9E3779B97F4A7C15ull)) {
  if (options_.num_tasks < 1) throw std::invalid_argument("ReplayStore: num_tasks < 1");
  if (options_.max_batch < 1) throw std::invalid_argument("ReplayStore: max_batch < 1");
  online_.reserve(options_.num_tasks);
  for (int t = 0; t < options_.num_tasks; ++t) online_.emplace_back(options_.capacity_per_task);
  if (!options_.prior_dataset.empty()) LoadPriorFile(options_.prior_dataset);
  if (!options_.demo_dataset.empty()) LoadDemoFile(options_.demo_dataset);
  if (!options_.wal_dir.empty()) Recover();
}

ReplayStore::~ReplayStore() {
  try {
    Shutdown();
  } catch (const std::exception& e) {
    spdlog::error("replay: shutdown: {}", e.what());
  }
}

void ReplayStore::Recover() {
  std::lock_guard<std::mutex> lock(mu_);
  wal_ = std::make_unique<storage::Wal>(
      storage::Wal::Options{options_.wal_dir, options_.segment_bytes, options_.flush_interval_ms});
  uint64_t skipped = 0;
  wal_->Recover([&](std::string_view payload) -> std::optional<storage::Wal::Key> {
    auto rec = storage::DecodeWalRecord(payload);
    if (!rec) {
      ++skipped;
      return std::nullopt;
    }
    if (auto* marks = std::get_if<storage::HighWaterMarks>(&*rec)) {
      for (const auto& [actor, next] : *marks) {
        auto& m = next_seq_[actor];
        m = std::max(m, next);
      }
      return std::nullopt;
    }
    if (auto* accounts = std::get_if<storage::SeqAccounts>(&*rec)) {
      ledger_.Restore(*accounts);  // the segment's start: all counted before it
      return std::nullopt;
    }
    if (auto* start = std::get_if<storage::IncarnationStart>(&*rec)) {
      ledger_.Start(*start);
      return std::nullopt;
    }
    const auto& w = std::get<storage::WalTransition>(*rec);
    auto& next = next_seq_[w.actor];
    if (w.seq < next || w.task < 0 || w.task >= options_.num_tasks) {
      ++skipped;  // duplicate within the log, or a task this config doesn't have
      if (w.seq >= next) next = w.seq + 1;
      return std::nullopt;
    }
    next = w.seq + 1;
    ledger_.Record(w.actor, 0, w.seq, /*accepted=*/true);
    Table& table = online_[static_cast<size_t>(w.task)];
    const uint64_t ordinal = table.inserted();
    if (table.Insert(w.View())) ++evictions_;
    online_has_q_ = online_has_q_ || w.has_prior_q;
    ++recovered_;
    return storage::Wal::Key{w.task, ordinal};
  });
  if (skipped) spdlog::warn("replay: skipped {} WAL records while recovering", skipped);
  // Rate limiter: the restored items count as inserts; the sample count puts
  // the limiter where the last saved state had it (the middle of its window
  // without one).
  RateLimiter::State s;
  for (const Table& t : online_) {
    s.inserts += static_cast<int64_t>(t.inserted());
    s.deletes += static_cast<int64_t>(t.inserted()) - t.size();
  }
  RemoveAbandonedTempFiles(std::filesystem::path(LimiterStatePath()).parent_path().string());
  std::string limiter_error;
  const auto saved = ReadLimiterState(LimiterStatePath(), &limiter_error);
  if (!limiter_error.empty()) {
    spdlog::warn("replay: {}; the limiter starts at the middle of its window", limiter_error);
  }
  limiter_.Restore(limiter_.ResumeFrom(s, saved));
  if (saved && limiter_.SameWindow(*saved)) {
    spdlog::info("replay: rate limiter resumed from {} (samples {} of {} inserts then)",
                 LimiterStatePath(), saved->state.samples, saved->state.inserts);
  } else if (saved) {
    spdlog::warn(
        "replay: {} was saved under another samples_per_insert or window; the limiter "
        "starts at the middle of its window",
        LimiterStatePath());
  }
  wal_->SetPreamble([this] {  // runs under mu_ (Append)
    return std::vector<std::string>{storage::EncodeHighWater(next_seq_),
                                    storage::EncodeSeqAccounts(ledger_.accounts())};
  });
  if (recovered_ || !next_seq_.empty()) {
    spdlog::info("replay: recovered {} transitions from {} ({} actors)", recovered_,
                 options_.wal_dir, next_seq_.size());
  }
}

InsertResult ReplayStore::Insert(uint32_t actor, uint64_t first_seq, const Batch& batch,
                                 uint64_t incarnation) {
  InsertResult r;
  int64_t evicted = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (shut_down_) {  // late callbacks during shutdown: ignored, not counted
      r.dropped = std::max(batch.size, 0);
      return r;
    }
    auto who = [actor] { return "actor " + std::to_string(actor); };  // only built to log
    if (batch.size <= 0 || batch.size > options_.max_batch ||
        first_seq > std::numeric_limits<uint64_t>::max() - static_cast<uint64_t>(batch.size)) {
      drops_.Drop(drop::kAbsurdLength, who() + ", size " + std::to_string(batch.size));
      r.dropped = std::max(batch.size, 1);
      return r;
    }
    if (!ShapeOk(batch)) {
      drops_.Drop(drop::kWrongDims, who() + ", size " + std::to_string(batch.size));
      r.dropped = batch.size;
      return r;
    }
    // Now on RestartSafeSeqBase's clock (core/wire_codec.h): microseconds since the epoch.
    const uint64_t now_us = std::chrono::duration_cast<std::chrono::microseconds>(
                                std::chrono::system_clock::now().time_since_epoch())
                                .count();
    const uint64_t horizon = now_us + options_.seq_horizon;
    if (first_seq + static_cast<uint64_t>(batch.size) > horizon) {
      drops_.Drop(drop::kImplausibleSeq, who() + ", seq " + std::to_string(first_seq));
      r.dropped = batch.size;
      return r;
    }
    if (incarnation > first_seq) incarnation = 0;  // not a start this batch can be of
    if (incarnation != 0 && ledger_.IsNew(actor, incarnation)) {
      // Logged before its rows: recovery counts them in this incarnation.
      if (wal_) {
        try {
          wal_->Append(storage::EncodeIncarnation({actor, incarnation}), std::nullopt);
        } catch (const std::exception& e) {
          drops_.Drop(drop::kWalErrors, e.what());
          r.dropped = batch.size;
          r.wal_failed = true;
          return r;
        }
      }
      ledger_.Start({actor, incarnation});
    }
    const bool first_contact = next_seq_.find(actor) == next_seq_.end();
    uint64_t& next = next_seq_[actor];
    if (first_contact) next = first_seq;  // an actor's start is no gap
    const bool has_q = !batch.prior_q.empty();
    for (int i = 0; i < batch.size; ++i) {
      const uint64_t seq = first_seq + static_cast<uint64_t>(i);
      if (seq < next) {
        ++r.duplicates;
        continue;
      }
      const TransitionView t = RowOf(batch, i);
      if (t.task < 0 || t.task >= options_.num_tasks) {
        drops_.Drop(drop::kUnknownTask, who() + ", task " + std::to_string(t.task));
        ++r.dropped;
        next = seq + 1;
        ledger_.Record(actor, incarnation, seq, /*accepted=*/false);
        continue;
      }
      if (const char* fault = ValueFault(t)) {
        drops_.Drop(fault, who() + ", seq " + std::to_string(seq));
        ++r.dropped;
        next = seq + 1;
        ledger_.Record(actor, incarnation, seq, /*accepted=*/false);
        continue;
      }
      Table& table = online_[static_cast<size_t>(t.task)];
      if (wal_) {
        try {
          storage::EncodeTransitionTo(actor, seq, t, has_q, &record_);
          wal_->Append(record_, storage::Wal::Key{t.task, table.inserted()});
        } catch (const std::exception& e) {
          // Not stored, and nothing after it either: a later row would move
          // the mark past it, and the retry of this batch (InsertResult)
          // would find it a duplicate.
          drops_.Drop(drop::kWalErrors, e.what());
          ++r.dropped;
          r.wal_failed = true;
          break;
        }
      }
      next = seq + 1;
      ledger_.Record(actor, incarnation, seq, /*accepted=*/true);
      if (table.Insert(t)) ++evicted;
      ++r.accepted;
    }
    if (r.duplicates) {
      drops_.Drop(drop::kDuplicates, who() + ", seqs from " + std::to_string(first_seq),
                  static_cast<uint64_t>(r.duplicates));
    }
    inserts_ += static_cast<uint64_t>(r.accepted);
    evictions_ += static_cast<uint64_t>(evicted);
    online_has_q_ = online_has_q_ || (has_q && r.accepted > 0);
    if (wal_ && evicted) wal_->DeleteEvictedSegments(FirstLiveLocked());
  }
  if (r.accepted) limiter_.Insert(r.accepted);
  if (evicted) limiter_.Delete(evicted);
  return r;
}

std::vector<uint64_t> ReplayStore::FirstLiveLocked() const {
  std::vector<uint64_t> first(online_.size());
  for (size_t t = 0; t < online_.size(); ++t) first[t] = online_[t].first_ordinal();
  return first;
}

bool ReplayStore::Sample(TableKind kind, int n, Batch* out, int task, int demo_n) {
  std::lock_guard<std::mutex> lock(mu_);
  return SampleLocked(kind, n, out, task, demo_n);
}

bool ReplayStore::SampleLocked(TableKind kind, int n, Batch* out, int task, int demo_n) {
  auto fail = [&] {
    out->Resize(0);
    out->prior_q.clear();
    out->demo_count = 0;
    return false;
  };
  if (n < 1 || n > options_.max_sample || task >= options_.num_tasks || demo_n < 0) {
    ++bad_sample_requests_;
    return fail();
  }
  if (kind == TableKind::kDemo) demo_n = n;
  demo_n = std::min(demo_n, n);
  if (demo_.empty() && kind != TableKind::kDemo) demo_n = 0;  // no demo table: all from `kind`
  const bool use_prior =
      kind == TableKind::kPrior || kind == TableKind::kMixed || kind == TableKind::kUniform;
  const bool use_online =
      kind == TableKind::kOnline || kind == TableKind::kMixed || kind == TableKind::kUniform;
  auto prior_n = [&](int t) -> int64_t { return use_prior ? prior_.size(t) : 0; };
  auto online_n = [&](int t) -> int64_t {
    return use_online ? online_[static_cast<size_t>(t)].size() : 0;
  };
  // Eligible tasks: demo_eligible_ for the demo rows, eligible_ for the others.
  demo_eligible_.clear();
  eligible_.clear();
  for (int t = 0; t < options_.num_tasks; ++t) {
    if (task >= 0 && t != task) continue;
    if (demo_.size(t) > 0) demo_eligible_.push_back(t);
    if (prior_n(t) + online_n(t) > 0) eligible_.push_back(t);
  }
  if ((demo_n > 0 && demo_eligible_.empty()) || (n > demo_n && eligible_.empty())) return fail();
  out->Resize(n);
  out->demo_count = demo_n;
  const bool with_q = (use_prior && prior_.has_q()) || (use_online && online_has_q_) ||
                      (demo_n > 0 && demo_.has_q());
  if (with_q) {
    out->prior_q.assign(static_cast<size_t>(n), 0.f);
  } else {
    out->prior_q.clear();
  }
  std::uniform_int_distribution<size_t> pick_demo_task(
      0, std::max<size_t>(demo_eligible_.size(), 1) - 1);
  for (int i = 0; i < demo_n; ++i) {
    const int t = demo_eligible_[demo_eligible_.size() == 1 ? 0 : pick_demo_task(task_rng_)];
    demo_.Get(t, selector_->Select(demo_.size(t)), out, i);
    if (with_q && !demo_.has_q()) out->prior_q[static_cast<size_t>(i)] = 0.f;
  }
  if (n > demo_n) {
    std::uniform_int_distribution<size_t> pick_task(0, eligible_.size() - 1);
    // kUniform: a task with probability proportional to its items.
    int64_t total = 0;
    if (kind == TableKind::kUniform) {
      cumulative_.clear();
      for (int t : eligible_) cumulative_.push_back(total += prior_n(t) + online_n(t));
    }
    std::uniform_int_distribution<int64_t> pick_item(0, std::max<int64_t>(total, 1) - 1);
    for (int i = demo_n; i < n; ++i) {
      int t;
      if (kind == TableKind::kUniform) {
        const int64_t k = pick_item(task_rng_);
        t = eligible_[static_cast<size_t>(
            std::upper_bound(cumulative_.begin(), cumulative_.end(), k) - cumulative_.begin())];
      } else {
        t = eligible_[eligible_.size() == 1 ? 0 : pick_task(task_rng_)];
      }
      const int64_t p = prior_n(t);
      const int64_t j = selector_->Select(p + online_n(t));
      if (j < p) {
        prior_.Get(t, j, out, i);
        if (with_q && !prior_.has_q()) out->prior_q[static_cast<size_t>(i)] = 0.f;
      } else {
        online_[static_cast<size_t>(t)].Get(j - p, out, i);
        if (with_q && !online_has_q_) out->prior_q[static_cast<size_t>(i)] = 0.f;
      }
    }
  }
  samples_ += static_cast<uint64_t>(n);
  return true;
}

ReplayStore::SampleStatus ReplayStore::AwaitSample(TableKind kind, int n,
                                                   std::chrono::milliseconds timeout, Batch* out,
                                                   int task, int demo_n) {
  if (n < 1 || n > options_.max_sample) {
    std::lock_guard<std::mutex> lock(mu_);
    ++bad_sample_requests_;
    out->Resize(0);
    out->prior_q.clear();
    return SampleStatus::kEmpty;
  }
  if (RateLimited(kind)) {
    switch (limiter_.AwaitAndRecordSample(n, timeout)) {
      case RateLimiter::Wait::kOk:
        break;
      case RateLimiter::Wait::kTimeout:
        return SampleStatus::kTimeout;
      case RateLimiter::Wait::kCancelled:
        return SampleStatus::kCancelled;
    }
  } else if (limiter_.cancelled()) {
    return SampleStatus::kCancelled;
  }
  return Sample(kind, n, out, task, demo_n) ? SampleStatus::kOk : SampleStatus::kEmpty;
}

void ReplayStore::LoadPrior(const Batch& data) { LoadStatic(&prior_, data, "<memory>", "prior"); }

void ReplayStore::LoadPriorFile(const std::string& path) { LoadStaticFile(&prior_, path, "prior"); }

void ReplayStore::LoadDemos(const Batch& data) {
  LoadStatic(&demo_, data, "<memory>", "demonstration");
}

void ReplayStore::LoadDemoFile(const std::string& path) {
  LoadStaticFile(&demo_, path, "demonstration");
}

void ReplayStore::LoadStatic(TaskIndexedTable* table, const Batch& data, const std::string& path,
                             const char* what) {
  ValidateStatic(data, path);
  std::lock_guard<std::mutex> lock(mu_);
  table->Load(data, options_.num_tasks);
  if (path != "<memory>") {
    spdlog::info("replay: loaded {} {} transitions from {}{}", data.size, what, path,
                 options_.mask_prior_goals ? ", goals masked" : "");
  }
}

void ReplayStore::LoadStaticFile(TaskIndexedTable* table, const std::string& path,
                                 const char* what) {
  storage::Dataset ds = storage::ReadDataset(path);
  // The learner and the discriminator must see these and online states alike.
  if (options_.mask_prior_goals) MaskGoals(&ds.data);
  LoadStatic(table, ds.data, path, what);
}

void ReplayStore::ValidateStatic(const Batch& data, const std::string& path) const {
  if (!ShapeOk(data) || data.size < 0)
    throw storage::DatasetError(path, "batch vectors disagree with size");
  for (int i = 0; i < data.size; ++i) {
    const TransitionView t = RowOf(data, i);
    if (t.task < 0 || t.task >= options_.num_tasks) {
      throw storage::DatasetError(path, "transition " + std::to_string(i) + " has task id " +
                                            std::to_string(t.task) + " outside [0, " +
                                            std::to_string(options_.num_tasks) + ")");
    }
    if (const char* fault = ValueFault(t)) {
      throw storage::DatasetError(
          path, "transition " + std::to_string(i) + " has a value that is " + fault);
    }
  }
}

Batch ReplayStore::Contents(TableKind kind) const {
  std::lock_guard<std::mutex> lock(mu_);
  const bool use_demo = kind == TableKind::kDemo;
  const bool use_prior =
      (kind == TableKind::kPrior || kind == TableKind::kMixed) && !prior_.empty();
  const bool use_online = kind == TableKind::kOnline || kind == TableKind::kMixed;
  int64_t total = (use_prior ? prior_.size() : 0) + (use_demo ? demo_.size() : 0);
  if (use_online) {
    for (const Table& t : online_) total += t.size();
  }
  Batch out;
  out.Resize(static_cast<int>(total));
  if ((use_prior && prior_.has_q()) || (use_online && online_has_q_) ||
      (use_demo && demo_.has_q())) {
    out.prior_q.assign(static_cast<size_t>(total), 0.f);
  }
  int row = 0;
  if (use_demo) {
    for (int64_t i = 0; i < demo_.size(); ++i) demo_.GetInOrder(i, &out, row++);
  }
  if (use_prior) {
    for (int64_t i = 0; i < prior_.size(); ++i) prior_.GetInOrder(i, &out, row++);
  }
  if (use_online) {
    for (const Table& t : online_) {
      for (int64_t i = 0; i < t.size(); ++i) t.Get(i, &out, row++);
    }
  }
  return out;
}

void ReplayStore::CheckRoomForExport(const std::string& path, const Batch& data) const {
  // The floats of every row, a byte of terminal and four of task: the file's
  // size to within its header.
  const uint64_t row = sizeof(float) * (2 * kObsDim + kActDim + 2) + 5;
  const uint64_t need = row * static_cast<uint64_t>(data.size);
  if (need > options_.max_export_bytes) {
    throw std::runtime_error("export of " + std::to_string(need) + " bytes refused: above " +
                             std::to_string(options_.max_export_bytes));
  }
  std::error_code ec;
  const auto space = std::filesystem::space(std::filesystem::path(path).parent_path().empty()
                                                ? std::filesystem::path(".")
                                                : std::filesystem::path(path).parent_path(),
                                            ec);
  if (!ec && space.available < need + options_.export_reserve_bytes) {
    throw std::runtime_error(
        "export of " + std::to_string(need) + " bytes refused: " + std::to_string(space.available) +
        " bytes free, " + std::to_string(options_.export_reserve_bytes) + " kept in reserve");
  }
}

void ReplayStore::ExportOnline(const std::string& path, storage::DatasetMeta meta) const {
  // The demonstrations first (the oldest rows of each task), then the online tables.
  Batch data = Contents(TableKind::kDemo);
  const Batch online = Contents(TableKind::kOnline);
  meta.emplace("demo_transitions", std::to_string(data.size));
  if (data.size == 0) {
    data = online;
  } else {
    const int demos = data.size;
    data.Resize(demos + online.size);
    if (!data.prior_q.empty() || !online.prior_q.empty())
      data.prior_q.resize(static_cast<size_t>(data.size), 0.f);
    Batch src = online;
    if (!data.prior_q.empty() && src.prior_q.empty()) src.prior_q.assign(src.size, 0.f);
    for (int i = 0; i < online.size; ++i) CopyItem(src, i, &data, demos + i);
  }
  data.demo_count = 0;
  CheckRoomForExport(path, data);
  meta.emplace("source", "online");
  meta.emplace("num_tasks", std::to_string(options_.num_tasks));
  storage::WriteDataset(path, data, meta);
  spdlog::info("replay: exported {} online transitions to {}", data.size, path);
}

void ReplayStore::Flush() {
  // wal_ is set once in the constructor and synchronises itself; not holding
  // mu_ here keeps inserts and samples running during the fdatasync.
  if (wal_) wal_->Flush();
}

std::string ReplayStore::LimiterStatePath() const {
  return (std::filesystem::path(options_.wal_dir) / "limiter.state").string();
}

void ReplayStore::SaveLimiterState() {
  if (options_.wal_dir.empty()) return;
  if (!WriteLimiterState(LimiterStatePath(), limiter_.snapshot()) &&
      !limiter_state_warned_.exchange(true))
    spdlog::warn("replay: cannot write {} (warned once)", LimiterStatePath());
}

void ReplayStore::Shutdown() {
  SaveLimiterState();
  limiter_.Cancel();
  std::lock_guard<std::mutex> lock(mu_);
  if (shut_down_) return;
  shut_down_ = true;
  if (wal_) wal_->Close();
}

ReplayStats ReplayStore::stats() const {
  ReplayStats s;
  s.limiter = limiter_.state();
  std::lock_guard<std::mutex> lock(mu_);
  for (const Table& t : online_) s.online_size.push_back(t.size());
  for (int t = 0; t < options_.num_tasks; ++t) {
    s.prior_size.push_back(prior_.size(t));
    s.demo_size.push_back(demo_.size(t));
  }
  s.inserts = inserts_;
  s.recovered = recovered_;
  s.evictions = evictions_;
  s.samples = samples_;
  s.seq_gaps = ledger_.totals().gaps;
  s.bad_sample_requests = bad_sample_requests_;
  s.actors = next_seq_.size();
  s.drops = drops_.Snapshot();
  s.persist = wal_ != nullptr;
  if (wal_) s.wal = wal_->stats();
  return s;
}

Json ReplayStore::SeqAccounting() const {
  std::lock_guard<std::mutex> lock(mu_);
  Json j = ledger_.ToJson();
  uint64_t held = 0;
  for (const Table& t : online_) held += static_cast<uint64_t>(t.size());
  // Every accepted row is held or was evicted (FIFO, or its segment deleted).
  const uint64_t accepted = ledger_.totals().accepted;
  j["evicted"] = accepted - std::min(accepted, held);
  return j;
}

uint64_t ReplayStore::NextSeq(uint32_t actor) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = next_seq_.find(actor);
  return it == next_seq_.end() ? 0 : it->second;
}

}  // namespace mtq::replay
