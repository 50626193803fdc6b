// Wal: an append-only write-ahead log of opaque records in rotating segment
// files. One job: make appended bytes durable and give them back after a crash.
//
// Records are buffered in memory and reach the kernel at a flush (or, past
// max_buffer_bytes, by a plain write inside Append), so what survives a crash
// is what the last Flush covered plus, at most, whole buffers written since.
//
// Layout (docs/replay.md): <dir>/wal-<16-digit index>.seg, each starting with
// the 8-byte magic "MTQWAL1\n", then records [u32 length][u32 crc32(payload)]
// [payload], little-endian. A background thread flushes (fflush + fdatasync)
// every flush_interval_ms, so a kill -9 loses at most the records appended in
// the last flush interval (plus the duration of one fdatasync).
//
// Bounded disk: each record may carry a Key (task, ordinal of the item in its
// task's FIFO table); DeleteEvictedSegments() removes closed segments all of
// whose keyed records are older than the live window of their task.
//
// Every new segment starts with the records returned by the preamble callback
// (the store writes its dedupe high-water marks and its per-incarnation
// sequence accounts there), so deleting older segments never loses state.
// Thread-safe.
#ifndef MTQ_STORAGE_WAL_H_
#define MTQ_STORAGE_WAL_H_

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace mtq::storage {

class Wal {
 public:
  struct Options {
    std::string dir;                     // created if missing
    uint64_t segment_bytes = 64u << 20;  // rotate once a segment reaches this size
    int flush_interval_ms = 200;         // <= 0: no background thread (Flush() by hand)
    size_t max_buffer_bytes = 1u << 20;  // a fuller buffer is written (not synced) in Append
  };
  struct Key {
    int32_t task = 0;
    uint64_t ordinal = 0;
  };
  struct Stats {
    uint64_t records_appended = 0;
    uint64_t bytes_appended = 0;
    uint64_t flushes = 0;
    uint64_t segments_created = 0;
    uint64_t segments_deleted = 0;
    uint64_t live_segments = 0;
    uint64_t records_recovered = 0;
    uint64_t bytes_cut = 0;  // torn/corrupt tail bytes removed by Recover
  };
  // Returns the key of a recovered record (or nullopt if it has none).
  using RecoverFn = std::function<std::optional<Key>(std::string_view payload)>;
  using PreambleFn = std::function<std::vector<std::string>()>;

  static constexpr uint32_t kMaxRecordBytes = 1u << 20;

  explicit Wal(Options options);  // throws std::runtime_error if dir can't be made
  ~Wal();                         // Close()
  Wal(const Wal&) = delete;
  Wal& operator=(const Wal&) = delete;

  // Reads every existing segment in order and calls fn on each valid record.
  // A truncated or corrupt record (bad length or crc) ends its segment: the
  // file is cut there (ftruncate) with a warning. Call once, before Append.
  void Recover(const RecoverFn& fn);

  // Called (under the Wal's lock, from inside Append) to get the first record
  // of each new segment, in order (empty ones skipped).
  void SetPreamble(PreambleFn fn);

  // Buffers one record (durable after the next flush). Throws on I/O errors.
  void Append(std::string_view payload, std::optional<Key> key = std::nullopt);
  // Makes everything appended so far durable (fflush + fdatasync).
  void Flush();
  // Deletes closed segments whose keyed records all have ordinal <
  // first_live[task] (tasks beyond the vector's end count as live).
  void DeleteEvictedSegments(const std::vector<uint64_t>& first_live);
  // Flushes, closes the active segment and stops the flush thread. Idempotent.
  void Close();

  Stats stats() const;
  const std::string& dir() const { return options_.dir; }

 private:
  struct Segment {
    uint64_t index = 0;
    std::string path;
    std::map<int32_t, uint64_t> max_ordinal;  // task -> newest ordinal inside
  };
  void OpenSegmentLocked();                        // requires mu_
  void PutRecordLocked(std::string_view payload);  // requires mu_
  void CloseActiveLocked();                        // requires mu_
  // Writes and syncs with mu_ held throughout (rotation, Close, full buffer).
  void FlushLocked();  // requires mu_
  // Swaps the buffer out under mu_, takes io_mu_, releases mu_, then writes
  // and syncs: Append waits for a string swap, not for an fdatasync. io_mu_ is
  // taken before mu_ is released, so flushes reach the file in order; it is
  // never held while acquiring mu_ (lock order: mu_, then io_mu_).
  void FlushHandoff(std::unique_lock<std::mutex>& lock);  // requires mu_ in lock
  // Writes pending_ then data to fd and fdatasyncs; what could not be
  // written stays in pending_. Returns true if it synced.
  bool WriteAndSyncIo(int fd, const std::string& data, const std::string& path,
                      bool sync = true);  // requires io_mu_
  // Writes the buffer to the kernel without fdatasync (the buffer is full):
  // the flush thread's next sync covers it.
  void WriteOutLocked();  // requires mu_
  void FlushLoop();
  std::string SegmentPath(uint64_t index) const;

  const Options options_;
  mutable std::mutex mu_;
  std::mutex io_mu_;       // serialises write/fdatasync/close of the active fd; after mu_
  std::string pending_;    // guarded by io_mu_: handed off but not written (I/O error)
  bool unsynced_ = false;  // guarded by io_mu_: written but not yet fdatasync'ed
  std::condition_variable stop_cv_;
  bool stop_ = false;              // guarded by mu_
  bool closed_ = false;            // guarded by mu_
  int fd_ = -1;                    // active segment, guarded by mu_
  uint64_t active_bytes_ = 0;      // guarded by mu_: including the unflushed buffer
  std::string buffer_;             // guarded by mu_: appended, not yet written to fd_
  std::string spare_;              // guarded by mu_: the other buffer (reused capacity)
  uint64_t next_index_ = 1;        // guarded by mu_
  std::vector<Segment> segments_;  // guarded by mu_: oldest first; back() is active if fd_ >= 0
  PreambleFn preamble_;            // guarded by mu_
  Stats stats_;                    // guarded by mu_
  std::thread flusher_;
};

}  // namespace mtq::storage

#endif  // MTQ_STORAGE_WAL_H_
