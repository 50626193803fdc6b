#include "replay_server/rate_limiter.h"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "core/atomic_file.h"
#include "core/text_proto.h"
#include "idl/state.pb.h"

namespace mtq::replay {

namespace {
double Offset(double spi, int64_t min_size) { return spi * static_cast<double>(min_size); }
}  // namespace

RateLimiter::RateLimiter(double samples_per_insert, int64_t min_size_to_sample, double error_buffer)
    : RateLimiter(samples_per_insert, min_size_to_sample,
                  Offset(samples_per_insert, min_size_to_sample) - error_buffer,
                  Offset(samples_per_insert, min_size_to_sample) + error_buffer) {
  if (error_buffer < 0) throw std::invalid_argument("RateLimiter: error_buffer < 0");
  if (samples_per_insert > 0 && error_buffer < std::max(1.0, samples_per_insert)) {
    throw std::invalid_argument("RateLimiter: error_buffer (" + std::to_string(error_buffer) +
                                ") must be >= max(1, samples_per_insert) (" +
                                std::to_string(samples_per_insert) + ")");
  }
}

RateLimiter::RateLimiter(double samples_per_insert, int64_t min_size_to_sample, double min_diff,
                         double max_diff)
    : spi_(samples_per_insert),
      min_size_(min_size_to_sample),
      min_diff_(min_diff),
      max_diff_(max_diff) {
  if (samples_per_insert < 0) throw std::invalid_argument("RateLimiter: samples_per_insert < 0");
  if (min_size_to_sample < 1) throw std::invalid_argument("RateLimiter: min_size_to_sample < 1");
  if (min_diff > max_diff) throw std::invalid_argument("RateLimiter: min_diff > max_diff");
}

bool RateLimiter::CanSampleLocked(int64_t n) const {
  if (state_.inserts - state_.deletes < min_size_) return false;
  if (spi_ == 0) return true;
  const double diff = static_cast<double>(state_.inserts) * spi_ -
                      static_cast<double>(state_.samples) - static_cast<double>(n);
  return diff >= min_diff_;
}

bool RateLimiter::CanInsertLocked(int64_t n) const {
  if (state_.inserts + n - state_.deletes <= min_size_) return true;
  if (spi_ == 0) return true;
  const double diff =
      static_cast<double>(state_.inserts + n) * spi_ - static_cast<double>(state_.samples);
  return diff <= max_diff_;
}

bool RateLimiter::CanSample(int64_t n) const {
  std::lock_guard<std::mutex> lock(mu_);
  return CanSampleLocked(n);
}

bool RateLimiter::CanInsert(int64_t n) const {
  std::lock_guard<std::mutex> lock(mu_);
  return CanInsertLocked(n);
}

void RateLimiter::Insert(int64_t n) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    state_.inserts += n;
  }
  cv_.notify_all();
}

void RateLimiter::Delete(int64_t n) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    state_.deletes += n;
  }
  cv_.notify_all();
}

void RateLimiter::Sample(int64_t n) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    state_.samples += n;
  }
  cv_.notify_all();
}

RateLimiter::Wait RateLimiter::AwaitAndRecordSample(int64_t n, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mu_);
  const bool ok = cv_.wait_for(lock, timeout, [&] { return cancelled_ || CanSampleLocked(n); });
  if (cancelled_) return Wait::kCancelled;
  if (!ok) return Wait::kTimeout;
  state_.samples += n;
  lock.unlock();
  cv_.notify_all();  // inserters may now fit
  return Wait::kOk;
}

RateLimiter::Wait RateLimiter::AwaitAndRecordInsert(int64_t n, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mu_);
  const bool ok = cv_.wait_for(lock, timeout, [&] { return cancelled_ || CanInsertLocked(n); });
  if (cancelled_) return Wait::kCancelled;
  if (!ok) return Wait::kTimeout;
  state_.inserts += n;
  lock.unlock();
  cv_.notify_all();
  return Wait::kOk;
}

RateLimiter::Wait RateLimiter::AwaitCanInsert(int64_t n, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mu_);
  const bool ok = cv_.wait_for(lock, timeout, [&] { return cancelled_ || CanInsertLocked(n); });
  if (cancelled_) return Wait::kCancelled;
  return ok ? Wait::kOk : Wait::kTimeout;
}

void RateLimiter::Cancel() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    cancelled_ = true;
  }
  cv_.notify_all();
}

bool RateLimiter::cancelled() const {
  std::lock_guard<std::mutex> lock(mu_);
  return cancelled_;
}

RateLimiter::State RateLimiter::state() const {
  std::lock_guard<std::mutex> lock(mu_);
  return state_;
}

void RateLimiter::Restore(const State& s) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    state_ = s;
  }
  cv_.notify_all();
}

RateLimiter::Snapshot RateLimiter::snapshot() const {
  Snapshot s;
  s.state = state();
  s.samples_per_insert = spi_;
  s.min_diff = min_diff_;
  s.max_diff = max_diff_;
  return s;
}

bool RateLimiter::SameWindow(const Snapshot& s) const {
  // The file holds 17 significant digits: equal doubles read back equal.
  return s.samples_per_insert == spi_ && s.min_diff == min_diff_ && s.max_diff == max_diff_;
}

RateLimiter::State RateLimiter::ResumeFrom(State recovered,
                                           const std::optional<Snapshot>& saved) const {
  double diff = Offset(spi_, min_size_);
  if (saved && SameWindow(*saved)) {
    diff = static_cast<double>(saved->state.inserts) * spi_ -
           static_cast<double>(saved->state.samples);
    diff = std::clamp(diff, min_diff_, max_diff_);
  }
  recovered.samples = std::max<int64_t>(
      0, static_cast<int64_t>(static_cast<double>(recovered.inserts) * spi_ - diff));
  return recovered;
}

namespace {
constexpr const char* kStateHeader = "mtq replay rate limiter (idl/state.proto LimiterState)";
// The first word of the one-line plain-text files of earlier builds.
constexpr const char* kPlainTextMagic = "mtq-rate-limiter-v2";

std::optional<RateLimiter::Snapshot> Checked(const RateLimiter::Snapshot& s,
                                             const std::string& path, std::string* error) {
  const RateLimiter::State& c = s.state;
  if (c.inserts < 0 || c.deletes < 0 || c.samples < 0 || c.deletes > c.inserts) {
    *error = path + ": impossible counters (inserts " + std::to_string(c.inserts) + ", deletes " +
             std::to_string(c.deletes) + ", samples " + std::to_string(c.samples) + ")";
    return {};
  }
  return s;
}
}  // namespace

bool WriteLimiterState(const std::string& path, const RateLimiter::Snapshot& s) {
  state::LimiterState m;
  m.set_samples_per_insert(s.samples_per_insert);
  m.set_min_diff(s.min_diff);
  m.set_max_diff(s.max_diff);
  m.set_inserts(s.state.inserts);
  m.set_deletes(s.state.deletes);
  m.set_samples(s.state.samples);
  // Rewritten every second: a kill must not tear it, a power cut may lose it.
  return WriteFileAtomically(path, {TextProto(m, kStateHeader)}, Durability::kKillSafe).empty();
}

std::optional<RateLimiter::Snapshot> ReadLimiterState(const std::string& path, std::string* error) {
  std::string ignored;
  if (error == nullptr) error = &ignored;
  error->clear();
  std::ifstream in(path);
  if (!in) return {};
  std::stringstream text;
  text << in.rdbuf();
  RateLimiter::Snapshot s;
  RateLimiter::State& c = s.state;
  std::istringstream words(text.str());
  std::string magic;
  if (words >> magic && magic == kPlainTextMagic) {
    if (!(words >> s.samples_per_insert >> s.min_diff >> s.max_diff >> c.inserts >> c.deletes >>
          c.samples)) {
      *error = path + ": malformed " + kPlainTextMagic + " line";
      return {};
    }
    return Checked(s, path, error);
  }
  state::LimiterState m;
  *error = ParseTextProto(text.str(), path, &m);
  if (!error->empty()) return {};
  if (m.ByteSizeLong() == 0) {  // an empty file parses, but holds no state
    *error = path + ": holds no limiter state";
    return {};
  }
  s.samples_per_insert = m.samples_per_insert();
  s.min_diff = m.min_diff();
  s.max_diff = m.max_diff();
  c.inserts = m.inserts();
  c.deletes = m.deletes();
  c.samples = m.samples();
  return Checked(s, path, error);
}

}  // namespace mtq::replay
