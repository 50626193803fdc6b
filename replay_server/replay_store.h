// ReplayStore: the replay server's logic without transport. Composes one
// online FIFO Table per task, one read-only prior Table, a Selector, a
// RateLimiter and (optionally) a Wal. Thread-safe.
//
//  * Insert(actor, first_seq, batch): validates, dedupes by (actor, seq) with a
//    per-actor high-water mark (only the unseen suffix of an overlapping batch
//    is inserted), appends each accepted transition to the WAL, then to its
//    task's table.
//  * Sample(kind, n): task-balanced uniform sampling: each of the n items picks
//    a task uniformly among the eligible (non-empty) tasks, then an item
//    uniformly within it. kMixed draws from prior(task) ∪ online(task).
//    kUniform: every item of prior ∪ online equally likely (tasks weighted by
//    their size), the single life's buffer.
//  * AwaitSample: the same behind the samples-per-insert rate limiter.
// See docs/replay.md for formats and semantics.
#ifndef MTQ_REPLAY_SERVER_REPLAY_STORE_H_
#define MTQ_REPLAY_SERVER_REPLAY_STORE_H_

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "core/batch.h"
#include "core/drop_tally.h"
#include "replay_server/rate_limiter.h"
#include "replay_server/selector.h"
#include "replay_server/seq_ledger.h"
#include "replay_server/table.h"
#include "storage/dataset.h"
#include "storage/wal.h"
#include "storage/wal_record.h"

namespace mtq::config {
class ReplayConfig;
}

namespace mtq::replay {

// kDemo: the demonstrations alone (a learner's behaviour-cloning warm start).
enum class TableKind { kOnline, kPrior, kMixed, kUniform, kDemo };
const char* TableKindName(TableKind kind);  // "online" | "prior" | "mixed" | "uniform" | "demo"
// Whether the learner's draws from the kind wait for the samples-per-insert
// limiter: the read-only tables alone (prior, demo) do not.
bool RateLimited(TableKind kind);
std::optional<TableKind> ParseTableKind(std::string_view name);  // nullopt if unknown

// Dropped incoming data, by kind. Units: wrong_dims and absurd_length count
// batches (their size can't be trusted); the others count transitions.
// The store's drop kinds (its DropTally's counters, "store_dropped" in the
// replay server's status):
//   wrong_dims     vectors disagree with batch.size (obs != size*39, ...)
//   absurd_length  size <= 0, size > max_batch, or seq range overflows
//   non_finite     NaN/inf in obs, action, reward, next_obs or prior_q
//   implausible_value  finite, beyond kMaxTransitionMagnitude (core/batch.h)
//   unknown_task   task id outside [0, num_tasks)
//   duplicates     seq below the actor's high-water mark (resent or reordered)
//   wal_errors     could not be logged (disk); not inserted, may be resent
namespace drop {
inline constexpr char kWrongDims[] = "wrong_dims";
inline constexpr char kAbsurdLength[] = "absurd_length";
inline constexpr char kNonFinite[] = "non_finite";
inline constexpr char kImplausibleValue[] = "implausible_value";
inline constexpr char kUnknownTask[] = "unknown_task";
// A seq beyond now (microseconds, RestartSafeSeqBase's clock) + seq_horizon:
// it would raise the actor's high-water mark above every real seq.
inline constexpr char kImplausibleSeq[] = "implausible_seq";
inline constexpr char kDuplicates[] = "duplicates";
inline constexpr char kWalErrors[] = "wal_errors";
}  // namespace drop

struct InsertResult {
  int accepted = 0;
  int duplicates = 0;
  int dropped = 0;  // invalid (not counting duplicates)
  // A WAL append failed (disk full, I/O error): that row and the rest of the
  // batch were not taken and the actor's mark stands before them. Insert the
  // same batch again later; the rows before it come back as duplicates.
  bool wal_failed = false;
};

struct ReplayStats {
  std::vector<int64_t> online_size;       // per task
  std::vector<int64_t> prior_size;        // per task
  std::vector<int64_t> demo_size;         // per task
  uint64_t inserts = 0;                   // accepted online transitions (this process)
  uint64_t recovered = 0;                 // transitions restored from the WAL at start
  uint64_t evictions = 0;                 // FIFO overwrites
  uint64_t samples = 0;                   // sampled items, all kinds
  uint64_t bad_sample_requests = 0;       // n outside [1, max_sample] or task out of range
  uint64_t seq_gaps = 0;                  // seqs of an actor incarnation never received
  uint64_t actors = 0;                    // distinct actor ids seen
  std::map<std::string, uint64_t> drops;  // by drop kind
  RateLimiter::State limiter;
  bool persist = false;
  storage::Wal::Stats wal;  // zero when !persist
};

class ReplayStore {
 public:
  struct Options {
    int num_tasks = 7;
    int64_t capacity_per_task = 200000;
    int64_t min_size_to_sample = 1000;  // rate limiter, over all online tables together
    double samples_per_insert = 256;
    double error_buffer = 25600;
    uint64_t seed = 1;
    int max_batch = 10000;        // larger incoming batches are "absurd_length"
    int max_sample = 65536;       // Sample()/AwaitSample() refuse larger n (returns false)
    std::string wal_dir;          // empty: no persistence
    int flush_interval_ms = 200;  // WAL flush bound
    uint64_t segment_bytes = 64u << 20;
    std::string prior_dataset;      // empty: no prior table
    std::string demo_dataset;       // empty: no demo table
    bool mask_prior_goals = false;  // goal masking: zero the prior's obs[36:39] on load
    // How far past the clock (microseconds since the epoch) a seq may run: an
    // incarnation numbers from its start time, one a transition (2^44 us is
    // 203 days of clock skew, or 1.7e13 transitions).
    uint64_t seq_horizon = uint64_t{1} << 44;
    // An export larger than this, or one that would leave the disk with less
    // than export_reserve_bytes free, is refused before a byte is written.
    uint64_t max_export_bytes = uint64_t{16} << 30;
    uint64_t export_reserve_bytes = uint64_t{1} << 30;
  };
  // Options from the run config. The WAL lives in <run_dir>/replay_wal when
  // config.persist() and run_dir is non-empty.
  static Options FromConfig(const mtq::config::ReplayConfig& config, int num_tasks,
                            const std::string& run_dir, uint64_t seed);

  // Allocates the tables, loads the prior dataset (DatasetError on failure)
  // and replays the WAL (tables + high-water marks).
  explicit ReplayStore(Options options);
  ~ReplayStore();  // Shutdown()
  ReplayStore(const ReplayStore&) = delete;
  ReplayStore& operator=(const ReplayStore&) = delete;

  // Transitions first_seq, first_seq+1, ... of one actor, of its
  // incarnation that numbered from `incarnation` on (0: not known). Never
  // blocks on the rate limiter (use rate_limiter().AwaitCanInsert for
  // backpressure).
  InsertResult Insert(uint32_t actor, uint64_t first_seq, const Batch& batch,
                      uint64_t incarnation = 0);

  // n items into *out (resized to n). task >= 0 restricts to that task.
  // The first demo_n rows (out->demo_count) come from the demo table,
  // task-balanced, the others from `kind` (kDemo: all n; without a demo
  // table demo_n is ignored). Returns false (out->size = 0) when no eligible
  // item exists or n is not in [1, max_sample]. out->prior_q
  // is filled (size n) when the sampled population can carry prior_q (a prior
  // table with prior_q for kPrior/kMixed, online inserts with prior_q for
  // kOnline/kMixed); items without one read 0. Not rate limited.
  bool Sample(TableKind kind, int n, Batch* out, int task = -1, int demo_n = 0);

  enum class SampleStatus { kOk, kTimeout, kCancelled, kEmpty };
  // Rate-limited kinds (RateLimited) wait for the limiter, which then counts
  // n samples (demo rows included: it paces updates), then sample.
  SampleStatus AwaitSample(TableKind kind, int n, std::chrono::milliseconds timeout, Batch* out,
                           int task = -1, int demo_n = 0);

  // Replaces the read-only prior table. Throws DatasetError (path "<memory>"
  // or the file's) on task ids outside [0, num_tasks) or non-finite values.
  void LoadPrior(const Batch& data);
  void LoadPriorFile(const std::string& path);
  // Replaces the read-only demo table, validated as LoadPrior.
  void LoadDemos(const Batch& data);
  void LoadDemoFile(const std::string& path);

  // Every item of the kind: kOnline = task 0's table oldest first, then task 1's...;
  // kPrior, kDemo = file order; kMixed = prior then online.
  Batch Contents(TableKind kind) const;
  // Writes Contents(kDemo) then Contents(kOnline) as a prior dataset file
  // (atomic): the demonstrations are prior data like the rest. meta gets
  // "source"="online", "num_tasks" and "demo_transitions" added unless present.
  // Throws std::runtime_error, writing nothing, when the file would pass
  // max_export_bytes or the disk's free space less export_reserve_bytes.
  void ExportOnline(const std::string& path, storage::DatasetMeta meta = {}) const;

  void Flush();     // WAL write + fdatasync now (no-op without persistence)
  void Shutdown();  // saves the limiter state, cancels its waits, closes the WAL. Idempotent.
  // Writes the rate limiter's counters beside the WAL, which the next start
  // resumes from (no-op without persistence). The service calls it every second.
  void SaveLimiterState();

  RateLimiter& rate_limiter() { return limiter_; }
  ReplayStats stats() const;
  const DropTally& drops() const { return drops_; }
  // The ledger of every actor incarnation's seqs (SeqLedger::ToJson), with
  // "evicted": accepted rows no longer held.
  Json SeqAccounting() const;
  // The next sequence number expected from actor (0 if never seen).
  uint64_t NextSeq(uint32_t actor) const;
  int num_tasks() const { return options_.num_tasks; }

 private:
  void Recover();  // constructor only
  std::string LimiterStatePath() const;
  void CheckRoomForExport(const std::string& path, const Batch& data) const;
  // Throws DatasetError(path) on shape, task ids or non-finite values.
  void ValidateStatic(const Batch& data, const std::string& path) const;
  // Validates data and replaces *table (prior_ or demo_) with it; takes mu_.
  void LoadStatic(TaskIndexedTable* table, const Batch& data, const std::string& path,
                  const char* what);
  void LoadStaticFile(TaskIndexedTable* table, const std::string& path, const char* what);
  bool SampleLocked(TableKind kind, int n, Batch* out, int task, int demo_n);  // requires mu_
  std::vector<uint64_t> FirstLiveLocked() const;                               // requires mu_

  const Options options_;
  RateLimiter limiter_;  // own lock; never acquired while holding mu_ for waiting
  std::atomic<bool> limiter_state_warned_{false};

  mutable std::mutex mu_;               // guards everything below
  std::vector<Table> online_;           // guarded by mu_: one per task
  TaskIndexedTable prior_;              // guarded by mu_: empty until loaded
  TaskIndexedTable demo_;               // guarded by mu_: empty until loaded
  bool online_has_q_ = false;           // guarded by mu_
  storage::HighWaterMarks next_seq_;    // guarded by mu_: actor -> next expected seq
  std::mt19937_64 task_rng_;            // guarded by mu_
  std::unique_ptr<Selector> selector_;  // guarded by mu_
  DropTally drops_{
      "transition",
      {drop::kWrongDims, drop::kAbsurdLength, drop::kNonFinite, drop::kImplausibleValue,
       drop::kUnknownTask, drop::kImplausibleSeq, drop::kDuplicates, drop::kWalErrors},
      {drop::kDuplicates}};
  uint64_t inserts_ = 0, recovered_ = 0, evictions_ = 0, samples_ = 0;  // guarded by mu_
  SeqLedger ledger_;                                                    // guarded by mu_
  uint64_t bad_sample_requests_ = 0;                                    // guarded by mu_
  std::vector<int32_t> eligible_;       // guarded by mu_: scratch for Sample
  std::vector<int32_t> demo_eligible_;  // guarded by mu_: scratch for Sample
  std::vector<int64_t> cumulative_;     // guarded by mu_: scratch for kUniform
  std::string record_;                  // guarded by mu_: scratch WAL record for Insert
  std::unique_ptr<storage::Wal> wal_;   // internally synchronised; Append only under mu_ (preamble)
  bool shut_down_ = false;              // guarded by mu_
};

}  // namespace mtq::replay

#endif  // MTQ_REPLAY_SERVER_REPLAY_STORE_H_
