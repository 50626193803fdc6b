// Seeded fuzzing of the replay parts that take untrusted bytes: Insert
// batches, WAL segments and dataset files. Deterministic (fixed seeds).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "replay_server/replay_store.h"
#include "storage/dataset.h"
#include "storage/wal.h"
#include "tests/common/batches.h"

namespace mtq::replay {
namespace {

namespace fs = std::filesystem;
using testing::MakeBatch;
using testing::TempDir;

std::string ReadAll(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}
void WriteAll(const std::string& path, const std::string& s) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << s;
}

TEST(FuzzTest, RandomBatchesAreAllAccountedFor) {
  ReplayStore::Options o;
  o.num_tasks = 4;
  o.capacity_per_task = 200;
  o.min_size_to_sample = 1;
  o.samples_per_insert = 0;
  o.error_buffer = 0;
  o.max_batch = 64;
  ReplayStore store(o);
  std::mt19937_64 rng(1234);
  auto coin = [&](double p) { return std::uniform_real_distribution<double>(0, 1)(rng) < p; };
  uint64_t accepted = 0, duplicates = 0, row_drops = 0, absurd = 0, wrong = 0;
  std::vector<uint64_t> next(3, 0);
  for (int it = 0; it < 3000; ++it) {
    const uint32_t actor = static_cast<uint32_t>(rng() % 3);
    const int n = static_cast<int>(rng() % 80);  // sometimes 0, sometimes > max_batch
    Batch b = MakeBatch(std::max(n, 1), static_cast<int>(rng() % 4), static_cast<float>(it));
    if (n == 0) b.Resize(0);
    bool shape_ok = true;
    if (coin(0.05)) {
      b.obs.resize(rng() % (b.obs.size() + 5));
      shape_ok = b.obs.size() == static_cast<size_t>(n) * kObsDim;
    }
    if (coin(0.05)) {
      b.task.push_back(0);
      shape_ok = false;
    }
    if (coin(0.05)) {
      b.prior_q.resize(rng() % 3);
      shape_ok = shape_ok && (b.prior_q.empty() || b.prior_q.size() == static_cast<size_t>(n));
    }
    for (int i = 0; i < n && shape_ok; ++i) {
      if (coin(0.02)) b.task[i] = static_cast<int32_t>(rng());
      if (coin(0.02)) b.obs[static_cast<size_t>(i) * kObsDim + rng() % kObsDim] = NAN;
      if (coin(0.02)) b.reward[i] = -INFINITY;
      if (coin(0.02)) b.action[static_cast<size_t>(i) * kActDim + rng() % kActDim] = 3e30f;
    }
    // sequence numbers: mostly in order, sometimes resent or jumping
    uint64_t first = next[actor];
    if (coin(0.2) && first > 10) first -= rng() % 10;
    if (coin(0.05)) first += rng() % 5;
    const InsertResult r = store.Insert(actor, first, b);
    if (n <= 0 || n > o.max_batch) {
      ++absurd;
      ASSERT_EQ(r.accepted + r.duplicates, 0);
    } else if (!shape_ok) {
      ++wrong;
      ASSERT_EQ(r.accepted + r.duplicates, 0);
      ASSERT_EQ(r.dropped, n);
    } else {
      ASSERT_EQ(r.accepted + r.duplicates + r.dropped, n);
      accepted += static_cast<uint64_t>(r.accepted);
      duplicates += static_cast<uint64_t>(r.duplicates);
      row_drops += static_cast<uint64_t>(r.dropped);
    }
    next[actor] = store.NextSeq(actor);
  }
  const ReplayStats s = store.stats();
  const std::map<std::string, uint64_t>& d = s.drops;
  EXPECT_EQ(d.at(drop::kAbsurdLength), absurd);
  EXPECT_EQ(d.at(drop::kWrongDims), wrong);
  EXPECT_EQ(s.inserts, accepted);
  EXPECT_EQ(d.at(drop::kDuplicates), duplicates);
  EXPECT_EQ(d.at(drop::kNonFinite) + d.at(drop::kImplausibleValue) + d.at(drop::kUnknownTask),
            row_drops);
  EXPECT_GT(absurd, 0u);
  EXPECT_GT(wrong, 0u);
  EXPECT_GT(d.at(drop::kNonFinite), 0u);
  EXPECT_GT(d.at(drop::kImplausibleValue), 0u);
  EXPECT_GT(d.at(drop::kUnknownTask), 0u);
  EXPECT_GT(duplicates, 0u);
  Batch out;
  for (auto kind : {TableKind::kOnline, TableKind::kMixed}) {
    ASSERT_TRUE(store.Sample(kind, 256, &out));
    for (float v : out.obs) ASSERT_TRUE(std::isfinite(v));
    for (int32_t t : out.task) ASSERT_TRUE(t >= 0 && t < 4);
  }
}

TEST(FuzzTest, CorruptedWalNeverCrashesAndYieldsOnlyValidRecords) {
  TempDir tmp;
  std::mt19937_64 rng(99);
  for (int round = 0; round < 40; ++round) {
    const std::string dir = tmp / ("w" + std::to_string(round));
    {
      storage::Wal wal({dir, 2048, 0});
      for (int i = 0; i < 60; ++i)
        wal.Append("rec-" + std::to_string(i) + std::string(i % 17, '.'));
    }
    std::vector<std::string> segs;
    for (const auto& e : fs::directory_iterator(dir)) segs.push_back(e.path().string());
    // corrupt a few random bytes / truncate / append garbage
    for (int k = 0; k < 3; ++k) {
      const std::string& seg = segs[rng() % segs.size()];
      std::string bytes = ReadAll(seg);
      switch (rng() % 3) {
        case 0:
          if (!bytes.empty()) bytes[rng() % bytes.size()] ^= static_cast<char>(1 + rng() % 255);
          break;
        case 1:
          bytes.resize(rng() % (bytes.size() + 1));
          break;
        case 2:
          for (int j = 0; j < 20; ++j) bytes.push_back(static_cast<char>(rng()));
          break;
      }
      WriteAll(seg, bytes);
    }
    std::vector<std::string> got;
    storage::Wal wal({dir, 2048, 0});
    ASSERT_NO_THROW(wal.Recover([&](std::string_view p) {
      got.emplace_back(p);
      return std::nullopt;
    }));
    // whatever came back is a subsequence of what was written, in order
    size_t j = 0;
    for (int i = 0; i < 60 && j < got.size(); ++i) {
      if (got[j] == "rec-" + std::to_string(i) + std::string(i % 17, '.')) ++j;
    }
    EXPECT_EQ(j, got.size()) << "round " << round;
    // and a second recovery (after the cuts) gives the same records
    wal.Close();
    std::vector<std::string> again;
    storage::Wal wal2({dir, 2048, 0});
    wal2.Recover([&](std::string_view p) {
      again.emplace_back(p);
      return std::nullopt;
    });
    EXPECT_EQ(again, got);
  }
}

TEST(FuzzTest, CorruptedDatasetGivesDatasetErrorOrIdenticalData) {
  TempDir tmp;
  const std::string path = tmp / "d";
  const Batch b = MakeBatch(40, 1, 0.f, true);
  storage::WriteDataset(path, b, {{"k", "v"}});
  const std::string good = ReadAll(path);
  std::mt19937_64 rng(7);
  int errors = 0;
  for (int round = 0; round < 300; ++round) {
    std::string bytes = good;
    switch (rng() % 3) {
      case 0:
        bytes[rng() % bytes.size()] ^= static_cast<char>(1 + rng() % 255);
        break;
      case 1:
        bytes.resize(rng() % bytes.size());
        break;
      case 2:
        bytes.insert(rng() % bytes.size(), 1 + rng() % 8, static_cast<char>(rng()));
        break;
    }
    WriteAll(path, bytes);
    try {
      const storage::Dataset d = storage::ReadDataset(path);
      EXPECT_TRUE(testing::BatchesEqualBitwise(b, d.data))
          << round;  // only if the bytes still verify
    } catch (const storage::DatasetError& e) {
      ++errors;
      EXPECT_EQ(e.path(), path);
      EXPECT_FALSE(e.reason().empty());
    }
  }
  EXPECT_GT(errors, 290);
}

}  // namespace
}  // namespace mtq::replay
