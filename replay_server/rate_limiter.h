// RateLimiter: Reverb's samples-per-insert limiter. It keeps
//   diff = inserts * samples_per_insert - samples
// inside [min_diff, max_diff], where (Reverb's SampleToInsertRatio)
//   offset   = samples_per_insert * min_size_to_sample
//   min_diff = offset - error_buffer
//   max_diff = offset + error_buffer
// and allows no sample before (inserts - deletes) >= min_size_to_sample.
// Inserts are always allowed while (inserts + n - deletes) <= min_size_to_sample.
// samples_per_insert == 0 disables the ratio: only the min-size gate remains.
// Counts are items (one sampled item = one sample). Thread-safe.
#ifndef MTQ_REPLAY_SERVER_RATE_LIMITER_H_
#define MTQ_REPLAY_SERVER_RATE_LIMITER_H_

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>

namespace mtq::replay {

class RateLimiter {
 public:
  enum class Wait { kOk, kTimeout, kCancelled };

  struct State {
    int64_t inserts = 0;
    int64_t deletes = 0;
    int64_t samples = 0;
  };

  // Throws std::invalid_argument unless samples_per_insert >= 0,
  // min_size_to_sample >= 1, and (when samples_per_insert > 0)
  // error_buffer >= max(1, samples_per_insert): otherwise a single insert or
  // sample could never fit in the window and both sides would deadlock.
  RateLimiter(double samples_per_insert, int64_t min_size_to_sample, double error_buffer);

  // Explicit window (Reverb's RateLimiter constructor), min_diff <= max_diff.
  RateLimiter(double samples_per_insert, int64_t min_size_to_sample, double min_diff,
              double max_diff);

  double samples_per_insert() const { return spi_; }
  int64_t min_size_to_sample() const { return min_size_; }
  double min_diff() const { return min_diff_; }
  double max_diff() const { return max_diff_; }

  // Non-blocking checks for n items (n >= 1).
  bool CanSample(int64_t n) const;
  bool CanInsert(int64_t n) const;

  // Record what happened (never blocks; wakes waiters).
  void Insert(int64_t n);
  void Delete(int64_t n);  // items evicted/removed (lowers the min-size count)
  void Sample(int64_t n);

  // Wait until n items may be sampled (resp. inserted), then record them
  // atomically with the check. kTimeout/kCancelled record nothing.
  Wait AwaitAndRecordSample(int64_t n, std::chrono::milliseconds timeout);
  Wait AwaitAndRecordInsert(int64_t n, std::chrono::milliseconds timeout);

  // Waits until n inserts would fit, recording nothing (backpressure for a
  // caller that then inserts through ReplayStore::Insert, which records).
  Wait AwaitCanInsert(int64_t n, std::chrono::milliseconds timeout);

  // Wakes every waiter with kCancelled, now and for all later waits (shutdown).
  void Cancel();
  bool cancelled() const;

  State state() const;
  // Replaces the counters (recovery after restart).
  void Restore(const State& s);

  // The counters with the window they were counted in (what a restart reads).
  struct Snapshot {
    State state;
    double samples_per_insert = 0, min_diff = 0, max_diff = 0;
  };
  Snapshot snapshot() const;
  // Whether `s` was taken by a limiter with this one's ratio and window.
  bool SameWindow(const Snapshot& s) const;
  // The counters to Restore after a restart: `recovered` holds the inserts
  // and deletes found on disk; samples is set so that diff is `saved`'s
  // (clamped to the window) when it has this window, else the middle of the
  // window. Keeping diff, not the sample count, is right whichever of the two
  // lost its tail: inserts after the snapshot came with their share of samples.
  State ResumeFrom(State recovered, const std::optional<Snapshot>& saved) const;

 private:
  bool CanSampleLocked(int64_t n) const;  // requires mu_
  bool CanInsertLocked(int64_t n) const;  // requires mu_

  const double spi_;
  const int64_t min_size_;
  const double min_diff_;
  const double max_diff_;

  mutable std::mutex mu_;
  std::condition_variable cv_;  // signalled on every change and on Cancel
  State state_;                 // guarded by mu_
  bool cancelled_ = false;      // guarded by mu_
};

// The counters in a small file (a state::LimiterState in Protobuf text,
// idl/state.proto), so that a restarted replay server resumes the ratio
// where it stood (replay_wal/limiter.state). Write is atomic against a kill
// (WriteFileAtomically, no fsync) and returns false on an I/O error. Read
// returns nullopt for a missing file, and for a malformed one with *error
// saying why; the one-line plain-text files of earlier builds still read.
bool WriteLimiterState(const std::string& path, const RateLimiter::Snapshot& s);
std::optional<RateLimiter::Snapshot> ReadLimiterState(const std::string& path,
                                                      std::string* error = nullptr);

}  // namespace mtq::replay

#endif  // MTQ_REPLAY_SERVER_RATE_LIMITER_H_
