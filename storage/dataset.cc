#include "storage/dataset.h"

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <random>

#include "core/atomic_file.h"
#include "core/crc32.h"
#include "core/little_endian.h"
#include "idl/dataset.pb.h"

namespace mtq::storage {
namespace fs = std::filesystem;

namespace {

constexpr char kMagic[8] = {'M', 'T', 'Q', 'D', 'S', 'E', 'T', '1'};
constexpr uint32_t kMaxHeaderBytes = 16u << 20;

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

// One column: where its bytes live in the Batch.
struct ColumnRef {
  const char* name;
  const char* dtype;
  int width;
  size_t elem;  // bytes per value
};

constexpr ColumnRef kColumns[] = {
    {"obs", "f32", kObsDim, 4},      {"action", "f32", kActDim, 4}, {"reward", "f32", 1, 4},
    {"next_obs", "f32", kObsDim, 4}, {"terminal", "u8", 1, 1},      {"task", "i32", 1, 4},
    {"prior_q", "f32", 1, 4},
};

char* ColumnData(Batch& b, const std::string& name) {
  if (name == "obs") return reinterpret_cast<char*>(b.obs.data());
  if (name == "action") return reinterpret_cast<char*>(b.action.data());
  if (name == "reward") return reinterpret_cast<char*>(b.reward.data());
  if (name == "next_obs") return reinterpret_cast<char*>(b.next_obs.data());
  if (name == "terminal") return reinterpret_cast<char*>(b.terminal.data());
  if (name == "task") return reinterpret_cast<char*>(b.task.data());
  if (name == "prior_q") return reinterpret_cast<char*>(b.prior_q.data());
  return nullptr;
}

void CheckBatch(const std::string& path, const Batch& b) {
  const size_t n = static_cast<size_t>(b.size);
  if (b.size < 0 || b.obs.size() != n * kObsDim || b.action.size() != n * kActDim ||
      b.reward.size() != n || b.next_obs.size() != n * kObsDim || b.terminal.size() != n ||
      b.task.size() != n || !(b.prior_q.empty() || b.prior_q.size() == n)) {
    throw DatasetError(path, "batch vectors do not match size " + std::to_string(b.size));
  }
}

}  // namespace

void WriteDataset(const std::string& path, const Batch& b, const DatasetMeta& meta) {
  CheckBatch(path, b);
  const bool has_q = !b.prior_q.empty();
  Batch& mb = const_cast<Batch&>(b);  // ColumnData only reads through it here

  mtq::data::DatasetHeader header;
  header.set_version(kDatasetVersion);
  header.set_count(static_cast<uint64_t>(b.size));
  for (const auto& [k, v] : meta) (*header.mutable_meta())[k] = v;
  uint64_t offset = 0;
  uint32_t crc = 0;
  std::vector<std::pair<const char*, size_t>> chunks;
  for (const ColumnRef& c : kColumns) {
    if (std::string(c.name) == "prior_q" && !has_q) continue;
    const size_t bytes = static_cast<size_t>(b.size) * c.width * c.elem;
    auto* col = header.add_column();
    col->set_name(c.name);
    col->set_dtype(c.dtype);
    col->set_width(c.width);
    col->set_offset(offset);
    col->set_bytes(bytes);
    const char* data = ColumnData(mb, c.name);
    chunks.emplace_back(data, bytes);
    if (bytes) crc = mtq::Crc32(data, bytes, crc);
    offset += bytes;
  }
  header.set_payload_crc32(crc);
  const std::string hdr = header.SerializeAsString();

  char pre[16];
  std::memcpy(pre, kMagic, 8);
  PutU32(static_cast<uint32_t>(hdr.size()), pre + 8);
  PutU32(mtq::Crc32(hdr.data(), hdr.size()), pre + 12);
  std::vector<std::string_view> parts = {std::string_view(pre, sizeof(pre)), hdr};
  for (const auto& [data, bytes] : chunks) parts.emplace_back(data, bytes);
  const std::string error = WriteFileAtomically(path, parts);
  if (!error.empty()) throw DatasetError(path, error);
}

namespace {
// Opens `path`, reads and verifies the preamble and header (magic, length,
// crc, version); leaves `f` at the payload. *header_len gets the header size.
mtq::data::DatasetHeader ReadHeader(const std::string& path, File* f, uint64_t* file_size,
                                    uint32_t* header_len) {
  f->reset(std::fopen(path.c_str(), "rb"));
  if (!*f) throw DatasetError(path, std::string("cannot open: ") + std::strerror(errno));
  std::error_code ec;
  *file_size = fs::file_size(path, ec);
  if (ec) throw DatasetError(path, "cannot stat: " + ec.message());

  char pre[16];
  if (std::fread(pre, 1, 16, f->get()) != 16) throw DatasetError(path, "file too short for header");
  if (std::memcmp(pre, kMagic, 8) != 0) throw DatasetError(path, "bad magic (not a dataset file)");
  const uint32_t hdr_len = GetU32(pre + 8);
  const uint32_t hdr_crc = GetU32(pre + 12);
  if (hdr_len > kMaxHeaderBytes || 16 + uint64_t(hdr_len) > *file_size) {
    throw DatasetError(path, "header length " + std::to_string(hdr_len) + " out of range");
  }
  std::string hdr(hdr_len, '\0');
  if (std::fread(hdr.data(), 1, hdr_len, f->get()) != hdr_len) {
    throw DatasetError(path, "truncated header");
  }
  if (mtq::Crc32(hdr.data(), hdr.size()) != hdr_crc)
    throw DatasetError(path, "header crc mismatch");
  mtq::data::DatasetHeader header;
  if (!header.ParseFromString(hdr)) throw DatasetError(path, "header does not parse");
  if (header.version() != kDatasetVersion) {
    throw DatasetError(path, "unsupported version " + std::to_string(header.version()));
  }
  *header_len = hdr_len;
  return header;
}
}  // namespace

DatasetMeta ReadDatasetMeta(const std::string& path) {
  File f(nullptr);
  uint64_t file_size = 0;
  uint32_t hdr_len = 0;
  const mtq::data::DatasetHeader header = ReadHeader(path, &f, &file_size, &hdr_len);
  DatasetMeta meta;
  for (const auto& [k, v] : header.meta()) meta[k] = v;
  return meta;
}

bool PriorQRange(const DatasetMeta& meta, float* lo, float* hi) {
  const auto a = meta.find(kMetaQMin), b = meta.find(kMetaQMax);
  if (a == meta.end() || b == meta.end()) return false;
  *lo = std::stof(a->second);
  *hi = std::stof(b->second);
  return true;
}

Dataset ReadDataset(const std::string& path) {
  File f(nullptr);
  uint64_t file_size = 0;
  uint32_t hdr_len = 0;
  const mtq::data::DatasetHeader header = ReadHeader(path, &f, &file_size, &hdr_len);
  const uint64_t payload_size = file_size - 16 - hdr_len;
  const uint64_t count = header.count();
  // each transition takes > 300 bytes, so this also rejects absurd counts
  if (count > payload_size || count > static_cast<uint64_t>(INT32_MAX)) {
    throw DatasetError(path, "count " + std::to_string(count) + " exceeds the payload size");
  }

  Dataset ds;
  Batch& b = ds.data;
  b.Resize(static_cast<int>(count));
  // columns: known names, matching dtype/width/bytes, tiling the payload in order
  std::vector<const mtq::data::Column*> cols;
  for (const auto& c : header.column()) cols.push_back(&c);
  std::sort(cols.begin(), cols.end(),
            [](const auto* a, const auto* c) { return a->offset() < c->offset(); });
  uint64_t pos = 0;
  uint32_t crc = 0;
  std::vector<std::string> seen;
  for (const auto* c : cols) {
    const ColumnRef* ref = nullptr;
    for (const ColumnRef& r : kColumns) {
      if (c->name() == r.name) ref = &r;
    }
    if (!ref) throw DatasetError(path, "unknown column '" + c->name() + "'");
    if (std::find(seen.begin(), seen.end(), c->name()) != seen.end()) {
      throw DatasetError(path, "duplicate column '" + c->name() + "'");
    }
    seen.push_back(c->name());
    const uint64_t bytes = count * ref->width * ref->elem;
    if (c->dtype() != ref->dtype || c->width() != ref->width || c->bytes() != bytes) {
      throw DatasetError(path, "column '" + c->name() + "' has dtype/width/bytes " + c->dtype() +
                                   "/" + std::to_string(c->width()) + "/" +
                                   std::to_string(c->bytes()) + ", expected " + ref->dtype + "/" +
                                   std::to_string(ref->width) + "/" + std::to_string(bytes));
    }
    if (c->offset() != pos) throw DatasetError(path, "column '" + c->name() + "' offset mismatch");
    if (ref->name == std::string("prior_q")) b.prior_q.resize(count);
    char* dst = ColumnData(b, c->name());
    if (bytes && std::fread(dst, 1, bytes, f.get()) != bytes) {
      throw DatasetError(path, "truncated payload in column '" + c->name() + "'");
    }
    if (bytes) crc = mtq::Crc32(dst, bytes, crc);
    pos += bytes;
  }
  for (const ColumnRef& r : kColumns) {
    if (std::string(r.name) != "prior_q" &&
        std::find(seen.begin(), seen.end(), r.name) == seen.end()) {
      throw DatasetError(path, std::string("missing column '") + r.name + "'");
    }
  }
  if (pos != payload_size) {
    throw DatasetError(path, "payload is " + std::to_string(payload_size) +
                                 " bytes, columns need " + std::to_string(pos));
  }
  if (crc != header.payload_crc32()) throw DatasetError(path, "payload crc mismatch");
  for (const auto& [k, v] : header.meta()) ds.meta[k] = v;
  return ds;
}

std::vector<float> NormalizePriorQ(const std::vector<float>& q, DatasetMeta* meta) {
  float lo = 0, hi = 0;
  for (size_t i = 0; i < q.size(); ++i) {
    if (!std::isfinite(q[i])) throw std::invalid_argument("NormalizePriorQ: non-finite Q value");
    if (i == 0 || q[i] < lo) lo = q[i];
    if (i == 0 || q[i] > hi) hi = q[i];
  }
  std::vector<float> out(q.size(), 0.f);
  if (hi > lo) {
    const double range = static_cast<double>(hi) - lo;
    for (size_t i = 0; i < q.size(); ++i) {
      out[i] = static_cast<float>((static_cast<double>(q[i]) - lo) / range);
    }
  }
  if (meta) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.9g", lo);
    (*meta)[kMetaQMin] = buf;
    std::snprintf(buf, sizeof(buf), "%.9g", hi);
    (*meta)[kMetaQMax] = buf;
  }
  return out;
}

namespace {

void CheckPriorQ(const Batch& data, const char* who) {
  if (!data.prior_q.empty() && data.prior_q.size() != static_cast<size_t>(data.size))
    throw std::invalid_argument(std::string(who) + ": " + std::to_string(data.prior_q.size()) +
                                " prior_q values for " + std::to_string(data.size) + " items");
}

}  // namespace

Batch KeepNewestPerTask(const Batch& data, int64_t keep) {
  CheckPriorQ(data, "KeepNewestPerTask");
  std::map<int32_t, int64_t> count, seen;
  for (int i = 0; i < data.size; ++i) ++count[data.task[i]];
  std::vector<int64_t> idx;
  for (int i = 0; i < data.size; ++i) {
    const int32_t t = data.task[i];
    if (keep <= 0 || seen[t]++ >= count[t] - keep) idx.push_back(i);
  }
  return Subset(data, idx);
}

Batch SampleUniformPerTask(const Batch& data, int64_t keep, uint64_t seed) {
  CheckPriorQ(data, "SampleUniformPerTask");
  if (keep <= 0) return data;
  std::map<int32_t, std::vector<int64_t>> by_task;
  for (int64_t i = 0; i < data.size; ++i) by_task[data.task[i]].push_back(i);
  std::mt19937_64 rng(seed);
  std::vector<int64_t> idx;
  for (auto& [task, items] : by_task) {
    const int64_t n = static_cast<int64_t>(items.size());
    const int64_t k = std::min(keep, n);
    // Partial Fisher-Yates: the first k entries become a uniform k-subset.
    for (int64_t j = 0; j < k; ++j) {
      std::uniform_int_distribution<int64_t> pick(j, n - 1);
      std::swap(items[j], items[pick(rng)]);
    }
    idx.insert(idx.end(), items.begin(), items.begin() + k);
  }
  std::sort(idx.begin(), idx.end());  // the export's order: each task oldest first
  return Subset(data, idx);
}

}  // namespace mtq::storage
