#include "storage/wal.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "core/crc32.h"
#include "core/little_endian.h"

namespace mtq::storage {
namespace fs = std::filesystem;

namespace {

constexpr char kMagic[8] = {'M', 'T', 'Q', 'W', 'A', 'L', '1', '\n'};
constexpr size_t kRecordHeader = 8;

std::runtime_error IoError(const std::string& what, const std::string& path) {
  return std::runtime_error("wal: " + what + " " + path + ": " + std::strerror(errno));
}

void SyncDir(const std::string& dir) {
  int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

// Parses "wal-<digits>.seg"; nullopt otherwise.
std::optional<uint64_t> SegmentIndex(const std::string& name) {
  if (name.size() < 9 || name.rfind("wal-", 0) != 0 || name.substr(name.size() - 4) != ".seg") {
    return std::nullopt;
  }
  const std::string digits = name.substr(4, name.size() - 8);
  if (digits.empty() || !std::all_of(digits.begin(), digits.end(), ::isdigit)) return std::nullopt;
  return std::stoull(digits);
}

}  // namespace

Wal::Wal(Options options) : options_(std::move(options)) {
  std::error_code ec;
  fs::create_directories(options_.dir, ec);
  if (ec) throw std::runtime_error("wal: cannot create " + options_.dir + ": " + ec.message());
  // never reuse an index, even if Recover is not called
  for (const auto& entry : fs::directory_iterator(options_.dir)) {
    if (auto idx = SegmentIndex(entry.path().filename().string())) {
      next_index_ = std::max(next_index_, *idx + 1);
    }
  }
  if (options_.flush_interval_ms > 0) flusher_ = std::thread([this] { FlushLoop(); });
}

Wal::~Wal() {
  try {
    Close();
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
  }
}

std::string Wal::SegmentPath(uint64_t index) const {
  char name[32];
  std::snprintf(name, sizeof(name), "wal-%016llu.seg", static_cast<unsigned long long>(index));
  return (fs::path(options_.dir) / name).string();
}

void Wal::SetPreamble(PreambleFn fn) {
  std::lock_guard<std::mutex> lock(mu_);
  preamble_ = std::move(fn);
}

void Wal::Recover(const RecoverFn& fn) {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<std::pair<uint64_t, std::string>> found;
  for (const auto& entry : fs::directory_iterator(options_.dir)) {
    if (!entry.is_regular_file()) continue;
    if (auto idx = SegmentIndex(entry.path().filename().string())) {
      found.emplace_back(*idx, entry.path().string());
    }
  }
  std::sort(found.begin(), found.end());
  std::string payload;
  for (const auto& [index, path] : found) {
    next_index_ = std::max(next_index_, index + 1);
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) throw IoError("cannot open", path);
    const uint64_t file_size = fs::file_size(path);
    char magic[8];
    if (std::fread(magic, 1, 8, f) != 8 || std::memcmp(magic, kMagic, 8) != 0) {
      std::fclose(f);
      spdlog::warn("wal: {} has no valid segment header ({} bytes); deleting it", path, file_size);
      stats_.bytes_cut += file_size;
      fs::remove(path);
      continue;
    }
    Segment seg{index, path, {}};
    uint64_t good = 8;  // offset after the last valid record
    std::string reason;
    while (true) {
      char hdr[kRecordHeader];
      const size_t got = std::fread(hdr, 1, kRecordHeader, f);
      if (got == 0) break;  // clean end
      if (got < kRecordHeader) {
        reason = "truncated record header";
        break;
      }
      const uint32_t len = GetU32(hdr);
      const uint32_t crc = GetU32(hdr + 4);
      if (len == 0 || len > kMaxRecordBytes) {
        reason = "bad record length " + std::to_string(len);
        break;
      }
      payload.resize(len);
      if (std::fread(payload.data(), 1, len, f) != len) {
        reason = "truncated record";
        break;
      }
      if (mtq::Crc32(payload.data(), static_cast<size_t>(len)) != crc) {
        reason = "crc mismatch";
        break;
      }
      good += kRecordHeader + len;
      ++stats_.records_recovered;
      if (auto key = fn(payload)) {
        auto& m = seg.max_ordinal[key->task];
        m = std::max(m, key->ordinal);
      }
    }
    std::fclose(f);
    if (good < file_size) {
      spdlog::warn("wal: {}: {} at offset {}; cutting {} tail bytes", path,
                   reason.empty() ? "trailing garbage" : reason, good, file_size - good);
      stats_.bytes_cut += file_size - good;
      if (::truncate(path.c_str(), static_cast<off_t>(good)) != 0) throw IoError("truncate", path);
    }
    segments_.push_back(std::move(seg));
  }
  stats_.live_segments = segments_.size();
}

void Wal::PutRecordLocked(std::string_view payload) {
  char hdr[kRecordHeader];
  PutU32(static_cast<uint32_t>(payload.size()), hdr);
  PutU32(mtq::Crc32(payload.data(), payload.size()), hdr + 4);
  buffer_.append(hdr, kRecordHeader);
  buffer_.append(payload.data(), payload.size());
  active_bytes_ += kRecordHeader + payload.size();
}

void Wal::OpenSegmentLocked() {
  const uint64_t index = next_index_++;
  const std::string path = SegmentPath(index);
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd_ < 0) throw IoError("cannot create", path);
  segments_.push_back(Segment{index, path, {}});
  ++stats_.segments_created;
  stats_.live_segments = segments_.size();
  buffer_.assign(kMagic, 8);
  active_bytes_ = 8;
  SyncDir(options_.dir);  // the new name itself must survive a crash
  if (preamble_) {
    for (const std::string& pre : preamble_()) {
      if (!pre.empty()) PutRecordLocked(pre);
    }
  }
}

void Wal::CloseActiveLocked() {
  if (fd_ < 0) return;
  FlushLocked();
  ::close(fd_);
  fd_ = -1;
}

void Wal::Append(std::string_view payload, std::optional<Key> key) {
  if (payload.empty() || payload.size() > kMaxRecordBytes) {
    throw std::invalid_argument("wal: record size out of range");
  }
  std::lock_guard<std::mutex> lock(mu_);
  if (closed_) throw std::runtime_error("wal: Append after Close");
  if (fd_ >= 0 && active_bytes_ + kRecordHeader + payload.size() > options_.segment_bytes) {
    CloseActiveLocked();  // rotate
  }
  if (fd_ < 0) OpenSegmentLocked();
  PutRecordLocked(payload);
  ++stats_.records_appended;
  stats_.bytes_appended += kRecordHeader + payload.size();
  if (key) {
    auto& m = segments_.back().max_ordinal[key->task];
    m = std::max(m, key->ordinal);
  }
  if (buffer_.size() >= options_.max_buffer_bytes) {
    try {
      WriteOutLocked();
    } catch (const std::exception& e) {
      // the record stays buffered (it is appended); later flushes retry
      spdlog::error("{}", e.what());
    }
  }
}

namespace {
// Writes data[*done..] to fd; *done tracks progress when it throws.
void WriteAll(int fd, const std::string& data, size_t* done, const std::string& path) {
  while (*done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + *done, data.size() - *done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw IoError("write", path);
    }
    *done += static_cast<size_t>(n);
  }
}
}  // namespace

bool Wal::WriteAndSyncIo(int fd, const std::string& data, const std::string& path, bool sync) {
  size_t done = 0;
  if (!pending_.empty()) {
    try {
      WriteAll(fd, pending_, &done, path);
    } catch (...) {
      pending_.erase(0, done);
      pending_ += data;
      if (done) unsynced_ = true;
      throw;
    }
    pending_.clear();
    unsynced_ = true;
    done = 0;
  }
  try {
    WriteAll(fd, data, &done, path);
  } catch (...) {
    pending_.append(data, done, std::string::npos);
    if (done) unsynced_ = true;
    throw;
  }
  if (done) unsynced_ = true;
  if (!unsynced_ || !sync) return false;
  if (::fdatasync(fd) != 0) throw IoError("fdatasync", path);
  unsynced_ = false;
  return true;
}

void Wal::FlushLocked() {
  if (fd_ < 0) return;
  std::string out;
  out.swap(buffer_);
  std::lock_guard<std::mutex> io(io_mu_);  // waits for an in-flight handoff flush
  if (WriteAndSyncIo(fd_, out, segments_.back().path)) ++stats_.flushes;
}

void Wal::WriteOutLocked() {
  if (fd_ < 0) return;
  std::string out = std::move(spare_);
  out.clear();
  out.swap(buffer_);
  std::lock_guard<std::mutex> io(io_mu_);
  try {
    WriteAndSyncIo(fd_, out, segments_.back().path, /*sync=*/false);
  } catch (...) {
    out.clear();
    spare_ = std::move(out);
    throw;
  }
  out.clear();
  spare_ = std::move(out);
}

void Wal::FlushHandoff(std::unique_lock<std::mutex>& lock) {
  if (fd_ < 0) return;
  std::string out = std::move(spare_);
  out.clear();
  out.swap(buffer_);
  const int fd = fd_;  // stays open while we hold io_mu_: closing needs it
  const std::string path = segments_.back().path;
  std::unique_lock<std::mutex> io(io_mu_);
  lock.unlock();
  bool synced = false;
  std::string error;
  try {
    synced = WriteAndSyncIo(fd, out, path);
  } catch (const std::exception& e) {
    error = e.what();
  }
  io.unlock();
  lock.lock();
  if (synced) ++stats_.flushes;
  out.clear();
  spare_ = std::move(out);
  if (!error.empty()) throw std::runtime_error(error);
}

void Wal::Flush() {
  std::unique_lock<std::mutex> lock(mu_);
  FlushHandoff(lock);
}

void Wal::FlushLoop() {
  std::unique_lock<std::mutex> lock(mu_);
  const auto interval = std::chrono::milliseconds(options_.flush_interval_ms);
  while (!stop_) {
    stop_cv_.wait_for(lock, interval, [&] { return stop_; });
    try {
      FlushHandoff(lock);
    } catch (const std::exception& e) {
      spdlog::error("{}", e.what());  // keep running; the next flush retries
    }
  }
}

void Wal::DeleteEvictedSegments(const std::vector<uint64_t>& first_live) {
  std::lock_guard<std::mutex> lock(mu_);
  // Only segments older than an open active segment: the active one holds the
  // preamble (high-water marks) that replaces what the deleted ones carried.
  if (fd_ < 0) return;
  const size_t closed = segments_.size() - 1;
  std::vector<Segment> keep;
  bool deleted = false;
  for (size_t i = 0; i < segments_.size(); ++i) {
    Segment& s = segments_[i];
    bool evicted = i < closed;
    for (const auto& [task, ord] : s.max_ordinal) {
      if (!evicted) break;
      if (task < 0 || static_cast<size_t>(task) >= first_live.size() ||
          ord >= first_live[static_cast<size_t>(task)]) {
        evicted = false;
      }
    }
    if (evicted) {
      std::error_code ec;
      fs::remove(s.path, ec);
      if (ec) {
        spdlog::warn("wal: cannot delete {}: {}", s.path, ec.message());
        keep.push_back(std::move(s));
      } else {
        ++stats_.segments_deleted;
        deleted = true;
      }
    } else {
      keep.push_back(std::move(s));
    }
  }
  segments_ = std::move(keep);
  stats_.live_segments = segments_.size();
  if (deleted) SyncDir(options_.dir);
}

void Wal::Close() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (closed_) return;
    closed_ = true;
    stop_ = true;
  }
  stop_cv_.notify_all();
  if (flusher_.joinable()) flusher_.join();
  std::lock_guard<std::mutex> lock(mu_);
  CloseActiveLocked();
}

Wal::Stats Wal::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

}  // namespace mtq::storage
