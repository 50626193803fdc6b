#include "storage/dataset.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "tests/common/batches.h"

namespace mtq::storage {
namespace {

namespace fs = std::filesystem;
using testing::BatchesEqualBitwise;
using testing::MakeBatch;
using testing::TempDir;

Batch Concat(const Batch& a, const Batch& b) {
  Batch c = a;
  c.size += b.size;
  c.obs.insert(c.obs.end(), b.obs.begin(), b.obs.end());
  c.action.insert(c.action.end(), b.action.begin(), b.action.end());
  c.reward.insert(c.reward.end(), b.reward.begin(), b.reward.end());
  c.next_obs.insert(c.next_obs.end(), b.next_obs.begin(), b.next_obs.end());
  c.terminal.insert(c.terminal.end(), b.terminal.begin(), b.terminal.end());
  c.task.insert(c.task.end(), b.task.begin(), b.task.end());
  c.prior_q.insert(c.prior_q.end(), b.prior_q.begin(), b.prior_q.end());
  return c;
}

// the reason of the DatasetError thrown by ReadDataset(path), "" if none
std::string ReadError(const std::string& path) {
  try {
    storage::ReadDataset(path);
  } catch (const storage::DatasetError& e) {
    EXPECT_EQ(e.path(), path);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
    return e.reason();
  }
  return "";
}

TEST(DatasetTest, WriteReadBitwiseWithPriorQAndMeta) {
  TempDir tmp;
  Batch b = Concat(MakeBatch(50, 0, 0.f, true), MakeBatch(30, 4, 1000.f, true));
  b.obs[5] = -0.f;       // bit patterns survive
  b.reward[3] = 1e-40f;  // denormal
  storage::DatasetMeta meta{{"run", "test"}, {"tasks", "reach,push"}};
  storage::WriteDataset(tmp / "d.mtqds", b, meta);
  const storage::Dataset d = storage::ReadDataset(tmp / "d.mtqds");
  EXPECT_TRUE(BatchesEqualBitwise(b, d.data));
  EXPECT_EQ(d.meta, meta);
  EXPECT_FALSE(fs::exists(tmp / "d.mtqds.tmp." + std::to_string(::getpid())));
}

TEST(DatasetTest, WithoutPriorQAndEmpty) {
  TempDir tmp;
  const Batch b = MakeBatch(7, 1, 3.f, false);
  storage::WriteDataset(tmp / "a", b);
  const storage::Dataset d = storage::ReadDataset(tmp / "a");
  EXPECT_TRUE(d.data.prior_q.empty());
  EXPECT_TRUE(BatchesEqualBitwise(b, d.data));
  Batch empty;
  storage::WriteDataset(tmp / "e", empty);
  EXPECT_EQ(storage::ReadDataset(tmp / "e").data.size, 0);
}

TEST(DatasetTest, RewriteReplacesAtomically) {
  TempDir tmp;
  storage::WriteDataset(tmp / "d", MakeBatch(5, 0, 0.f));
  const Batch b2 = MakeBatch(9, 2, 50.f);
  storage::WriteDataset(tmp / "d", b2);
  EXPECT_TRUE(BatchesEqualBitwise(b2, storage::ReadDataset(tmp / "d").data));
}

TEST(DatasetTest, InconsistentBatchRejectedOnWrite) {
  TempDir tmp;
  Batch b = MakeBatch(5, 0, 0.f);
  b.obs.pop_back();
  EXPECT_THROW(storage::WriteDataset(tmp / "d", b), storage::DatasetError);
  EXPECT_FALSE(fs::exists(tmp / "d"));
}

TEST(DatasetTest, CorruptFilesGiveClearErrors) {
  TempDir tmp;
  const std::string path = tmp / "d";
  storage::WriteDataset(path, MakeBatch(20, 0, 0.f, true));
  const auto size = fs::file_size(path);
  std::string bytes;
  {
    std::ifstream f(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(f), {});
  }
  auto write = [&](const std::string& s) { std::ofstream(path, std::ios::binary) << s; };

  EXPECT_NE(ReadError(tmp / "missing").find("cannot open"), std::string::npos);

  write(bytes.substr(0, 10));
  EXPECT_NE(ReadError(path).find("too short"), std::string::npos);

  write("NOTADATASETFILE!" + bytes.substr(16));
  EXPECT_NE(ReadError(path).find("magic"), std::string::npos);

  write(bytes.substr(0, size - 7));  // truncated payload
  EXPECT_NE(ReadError(path), "");

  std::string flipped = bytes;
  flipped[size - 3] ^= 0x40;  // payload bit flip
  write(flipped);
  EXPECT_NE(ReadError(path).find("payload crc"), std::string::npos);

  flipped = bytes;
  flipped[20] ^= 0x01;  // header bit flip
  write(flipped);
  EXPECT_NE(ReadError(path).find("header crc"), std::string::npos);

  flipped = bytes;
  flipped[8] = '\xff';  // absurd header length
  flipped[11] = '\x7f';
  write(flipped);
  EXPECT_NE(ReadError(path).find("header length"), std::string::npos);

  write(bytes + "extra");
  EXPECT_NE(ReadError(path).find("payload is"), std::string::npos);
}

TEST(DatasetTest, NormalizePriorQ) {
  storage::DatasetMeta meta;
  const auto q = storage::NormalizePriorQ({-2.f, 0.f, 6.f, 2.f}, &meta);
  EXPECT_EQ(q, (std::vector<float>{0.f, 0.25f, 1.f, 0.5f}));
  EXPECT_EQ(meta[kMetaQMin], "-2");
  EXPECT_EQ(meta[kMetaQMax], "6");
  EXPECT_EQ(storage::NormalizePriorQ({3.f, 3.f}), (std::vector<float>{0.f, 0.f}));
  EXPECT_TRUE(storage::NormalizePriorQ({}).empty());
  EXPECT_THROW(storage::NormalizePriorQ({1.f, std::nanf("")}), std::invalid_argument);
  // min/max text round-trips the float exactly
  storage::DatasetMeta m2;
  storage::NormalizePriorQ({0.1f, 123.456f}, &m2);
  EXPECT_EQ(std::stof(m2[kMetaQMin]), 0.1f);
  EXPECT_EQ(std::stof(m2[kMetaQMax]), 123.456f);
}

TEST(DatasetTest, KeepNewestPerTaskKeepsEachTasksTailInOrder) {
  // An export: task 2's items (oldest first), then task 0's.
  Batch a = MakeBatch(5, 2, 100.f), b = MakeBatch(3, 0, 200.f), data;
  data.Resize(8);
  for (int i = 0; i < 5; ++i) CopyItem(a, i, &data, i);
  for (int i = 0; i < 3; ++i) CopyItem(b, i, &data, 5 + i);
  for (int i = 0; i < 8; ++i) data.action[i * kActDim + 3] = 0.5f * i;  // distinct per item
  data.prior_q = {0, 1, 2, 3, 4, 5, 6, 7};
  Batch kept = storage::KeepNewestPerTask(data, 2);
  ASSERT_EQ(kept.size, 4);
  const std::vector<float>& kept_q = kept.prior_q;
  EXPECT_EQ(kept_q, (std::vector<float>{3, 4, 6, 7}));
  EXPECT_EQ(kept.task, (std::vector<int32_t>{2, 2, 0, 0}));
  for (int j = 0; j < kept.size; ++j) {
    const int i = static_cast<int>(kept_q[j]);  // q is the source index here
    EXPECT_EQ(kept.obs[j * kObsDim], data.obs[i * kObsDim]);
    EXPECT_EQ(kept.next_obs[j * kObsDim + 7], data.next_obs[i * kObsDim + 7]);
    EXPECT_EQ(kept.action[j * kActDim + 3], data.action[i * kActDim + 3]);
    EXPECT_EQ(kept.reward[j], data.reward[i]);
    EXPECT_EQ(kept.terminal[j], data.terminal[i]);
  }
  // keep above a task's count keeps all of it; keep <= 0 keeps everything.
  kept = storage::KeepNewestPerTask(data, 4);
  EXPECT_EQ(kept_q, (std::vector<float>{1, 2, 3, 4, 5, 6, 7}));
  kept = storage::KeepNewestPerTask(data, 0);
  EXPECT_EQ(kept.size, 8);
  data.prior_q = {1.f};
  EXPECT_THROW(storage::KeepNewestPerTask(data, 2), std::invalid_argument);
}

TEST(DatasetTest, SampleUniformPerTaskKeepsASeededSubsetOfEachTaskInOrder) {
  // task 1's 40 items, then task 3's 10; prior_q = the source index.
  Batch a = MakeBatch(40, 1, 100.f), b = MakeBatch(10, 3, 200.f), data;
  data.Resize(50);
  for (int i = 0; i < 40; ++i) CopyItem(a, i, &data, i);
  for (int i = 0; i < 10; ++i) CopyItem(b, i, &data, 40 + i);
  for (int i = 0; i < 50; ++i) data.prior_q.push_back(static_cast<float>(i));

  Batch kept = storage::SampleUniformPerTask(data, 12, 7);
  ASSERT_EQ(kept.size, 22);  // 12 of task 1, all 10 of task 3
  int task1 = 0, old_half = 0;
  for (int j = 0; j < kept.size; ++j) {
    const int i = static_cast<int>(kept.prior_q[j]);
    if (j > 0) {
      EXPECT_LT(kept.prior_q[j - 1], kept.prior_q[j]);  // source order, no repeats
    }
    EXPECT_EQ(kept.task[j], data.task[i]);
    EXPECT_EQ(kept.obs[j * kObsDim + 5], data.obs[i * kObsDim + 5]);
    EXPECT_EQ(kept.reward[j], data.reward[i]);
    if (kept.task[j] == 1) {
      ++task1;
      if (i < 20) ++old_half;
    }
  }
  EXPECT_EQ(task1, 12);
  // Not the newest: some of task 1's older half survives (newest-12 keeps none).
  EXPECT_GT(old_half, 0);
  // Seeded: the same seed picks the same items, another seed other items.
  EXPECT_EQ(storage::SampleUniformPerTask(data, 12, 7).prior_q, kept.prior_q);
  EXPECT_NE(storage::SampleUniformPerTask(data, 12, 8).prior_q, kept.prior_q);
  EXPECT_EQ(storage::SampleUniformPerTask(data, 0, 7).size, 50);
  data.prior_q = {1.f};
  EXPECT_THROW(storage::SampleUniformPerTask(data, 2, 7), std::invalid_argument);
}

}  // namespace
}  // namespace mtq::storage

namespace mtq::storage {
namespace {

// The shipped prior was written (and checksummed) by an earlier build: it must
// still verify, block by block, with today's CRC.
TEST(ShippedPriorTest, DatasetWrittenByAnEarlierBuildLoads) {
  const Dataset d = ReadDataset(std::string(MTQ_REPO_ROOT) + "/deploy/prior/prior.mtqd");
  EXPECT_GT(d.data.size, 0);
  EXPECT_EQ(d.data.prior_q.size(), static_cast<size_t>(d.data.size));
}

}  // namespace
}  // namespace mtq::storage
