#include "rl/checkpointer.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "core/atomic_file.h"
#include "core/crc32.h"
#include "core/nn/serialize.h"

namespace mtq::rl {
namespace {

namespace fs = std::filesystem;
constexpr char kMagic[8] = {'M', 'T', 'Q', 'C', 'K', 'P', 'T', '1'};

// "ckpt-000000123.bin" -> 123; nullopt for any other name (a stray
// "ckpt-old.bin" must not stop the learner).
std::optional<uint64_t> StepOf(const fs::path& p) {
  const std::string name = p.filename().string();
  if (name.size() <= 9 || name.rfind("ckpt-", 0) != 0 || p.extension() != ".bin")
    return std::nullopt;
  const std::string digits = name.substr(5, name.size() - 9);
  if (digits.size() > 19 ||
      !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return std::nullopt;
  }
  return std::stoull(digits);
}

// The first module with a NaN or infinity in its parameters or Adam state,
// or "": a diverged learner's state is no checkpoint to resume from.
std::string NonFiniteModule(const ckpt::Checkpoint& c) {
  for (const ckpt::Module& m : c.module()) {
    bool finite = nn::AllFinite(m.params());
    for (const auto* ts : {&m.adam().m(), &m.adam().v()}) {
      for (const nn::Tensor& t : *ts) finite = finite && nn::AllFinite(t);
    }
    if (!finite) return m.name();
  }
  return "";
}

}  // namespace

Checkpointer::Checkpointer(std::string dir, int keep) : dir_(std::move(dir)), keep_(keep) {
  fs::create_directories(dir_);
  // A learner killed inside Save leaves a checkpoint-sized temp file.
  if (const int n = RemoveAbandonedTempFiles(dir_)) {
    spdlog::info("checkpoints: removed {} temp files of killed writers in {}", n, dir_);
  }
}

std::vector<std::string> Checkpointer::List() const {
  std::vector<std::pair<uint64_t, std::string>> files;
  for (const auto& e : fs::directory_iterator(dir_)) {
    if (const auto step = StepOf(e.path())) files.emplace_back(*step, e.path().string());
  }
  std::sort(files.begin(), files.end(), std::greater<>());
  std::vector<std::string> out;
  for (auto& f : files) out.push_back(std::move(f.second));
  return out;
}

std::string Checkpointer::Save(const ckpt::Checkpoint& c) {
  if (const std::string bad = NonFiniteModule(c); !bad.empty()) {
    throw std::runtime_error("checkpoint not saved: non-finite values in module " + bad);
  }
  const std::string payload = c.SerializeAsString();
  char name[64];
  std::snprintf(name, sizeof(name), "ckpt-%012llu.bin",
                static_cast<unsigned long long>(c.update_step()));
  const std::string path = (fs::path(dir_) / name).string();
  const uint64_t len = payload.size();
  const uint32_t crc = Crc32(payload);
  const std::string error = WriteFileAtomically(
      path, {std::string_view(kMagic, sizeof(kMagic)),
             std::string_view(reinterpret_cast<const char*>(&len), sizeof(len)),
             std::string_view(reinterpret_cast<const char*>(&crc), sizeof(crc)), payload});
  if (!error.empty()) throw std::runtime_error("checkpoint not saved: " + error);
  // The newest keep_ at or below this step. Files above it are ones that did
  // not verify at start (a valid one would have been resumed from): counted,
  // they would push out the new checkpoints of the fresh start.
  int kept = 0;
  for (const std::string& f : List()) {
    if (*StepOf(f) > c.update_step()) continue;
    if (++kept > keep_) fs::remove(f);
  }
  return path;
}

ckpt::Checkpoint Checkpointer::Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  char magic[8];
  uint64_t len = 0;
  uint32_t crc = 0;
  in.read(magic, sizeof(magic));
  in.read(reinterpret_cast<char*>(&len), sizeof(len));
  in.read(reinterpret_cast<char*>(&crc), sizeof(crc));
  if (!in || std::memcmp(magic, kMagic, sizeof(kMagic)) != 0) {
    throw std::runtime_error(path + ": not a checkpoint (bad header)");
  }
  const auto size = fs::file_size(path);
  if (len > size) throw std::runtime_error(path + ": truncated");
  std::string payload(len, '\0');
  in.read(payload.data(), static_cast<std::streamsize>(len));
  if (!in) throw std::runtime_error(path + ": truncated");
  if (Crc32(payload) != crc) throw std::runtime_error(path + ": checksum mismatch (corrupt)");
  ckpt::Checkpoint c;
  if (!c.ParseFromString(payload)) throw std::runtime_error(path + ": unparsable");
  if (const std::string bad = NonFiniteModule(c); !bad.empty()) {
    throw std::runtime_error(path + ": non-finite values in module " + bad);
  }
  return c;
}

std::optional<ckpt::Checkpoint> Checkpointer::LoadLatest(std::string* path) const {
  for (const std::string& f : List()) {
    try {
      ckpt::Checkpoint c = Read(f);
      if (path != nullptr) *path = f;
      return c;
    } catch (const std::exception& e) {
      spdlog::error("skipping checkpoint {}; falling back to the previous one", e.what());
    }
  }
  return std::nullopt;
}

}  // namespace mtq::rl
