// Prior dataset files: transitions in a Protobuf-described compact binary file.
//
// Layout (docs/replay.md): "MTQDSET1" | u32 header_len | u32 crc32(header) |
// mtq.data.DatasetHeader (header_len bytes) | payload. The payload is the
// columns back to back in header order, sample-major like mtq::Batch:
// obs f32x39, action f32x4, reward f32, next_obs f32x39, terminal u8,
// task i32, and optionally prior_q f32. header.payload_crc32 covers the
// payload. Writes are atomic (temp file, fsync, rename, fsync dir).
#ifndef MTQ_STORAGE_DATASET_H_
#define MTQ_STORAGE_DATASET_H_

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/batch.h"

namespace mtq::storage {

inline constexpr uint32_t kDatasetVersion = 1;
// header.meta keys written by NormalizePriorQ
inline constexpr char kMetaQMin[] = "prior_q_min";
inline constexpr char kMetaQMax[] = "prior_q_max";

using DatasetMeta = std::map<std::string, std::string>;

struct Dataset {
  Batch data;  // prior_q empty when the file has no prior_q column
  DatasetMeta meta;
};

// Thrown for any unreadable, truncated, corrupt or inconsistent file.
class DatasetError : public std::runtime_error {
 public:
  DatasetError(std::string path, std::string reason)
      : std::runtime_error("dataset " + path + ": " + reason),
        path_(std::move(path)),
        reason_(std::move(reason)) {}
  const std::string& path() const { return path_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string path_, reason_;
};

// Writes `data` atomically to `path`. Throws DatasetError if the batch's
// vectors disagree with data.size or on I/O errors (the old file, if any, is
// then left untouched).
void WriteDataset(const std::string& path, const Batch& data, const DatasetMeta& meta = {});

// Reads and verifies (magic, header crc, column layout, sizes, payload crc).
Dataset ReadDataset(const std::string& path);
// The header's meta only (magic, header crc and version verified; the payload
// is not read): for a process that needs the prior's Q range, not its data.
DatasetMeta ReadDatasetMeta(const std::string& path);
// The raw Q range NormalizePriorQ stored in meta; false when meta has none.
bool PriorQRange(const DatasetMeta& meta, float* lo, float* hi);

// The newest `keep` items of each task of an export (which lists each task's
// items oldest first), in their order, prior_q with them. keep <= 0 keeps
// everything. Throws std::invalid_argument when prior_q is neither empty nor
// one value per item.
Batch KeepNewestPerTask(const Batch& data, int64_t keep);

// A uniform random `keep` items of each task (all of a task with fewer), without
// replacement, in the export's order, prior_q with them. The same seed picks the same
// items with the same standard library (std::uniform_int_distribution is
// implementation-defined). Unlike KeepNewestPerTask this keeps the buffer's mix: the
// newest items of a long pretraining are the latest policy's, and for a task that policy
// fails the older (e.g. expert-mixed) successes are the only good states the prior has.
// keep <= 0 keeps everything; throws like KeepNewestPerTask.
Batch SampleUniformPerTask(const Batch& data, int64_t keep, uint64_t seed);

// q_norm = (q - min) / (max - min) over the given raw Q values; all 0 when
// max == min. Stores min and max (as %.9g text) under kMetaQMin/kMetaQMax in
// *meta when meta is non-null. Throws std::invalid_argument on NaN/inf.
std::vector<float> NormalizePriorQ(const std::vector<float>& q, DatasetMeta* meta = nullptr);

}  // namespace mtq::storage

#endif  // MTQ_STORAGE_DATASET_H_
