#include "storage/wal.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "storage/wal_record.h"
#include "tests/common/batches.h"

namespace mtq::storage {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

std::vector<std::string> Segments(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::string> RecoverAll(const std::string& dir) {
  std::vector<std::string> got;
  storage::Wal wal({dir, 1 << 20, 0});
  wal.Recover([&](std::string_view p) {
    got.emplace_back(p);
    return std::nullopt;
  });
  return got;
}

TEST(WalTest, AppendFlushRecover) {
  TempDir tmp;
  {
    storage::Wal wal({tmp.path(), 1 << 20, 0});
    wal.Recover([](std::string_view) { return std::nullopt; });
    for (int i = 0; i < 100; ++i) wal.Append("record " + std::to_string(i));
    wal.Flush();
    EXPECT_EQ(wal.stats().records_appended, 100u);
    EXPECT_EQ(wal.stats().flushes, 1u);
  }
  const auto got = RecoverAll(tmp.path());
  ASSERT_EQ(got.size(), 100u);
  EXPECT_EQ(got[0], "record 0");
  EXPECT_EQ(got[99], "record 99");
}

TEST(WalTest, RotatesAtSegmentSize) {
  TempDir tmp;
  {
    storage::Wal wal({tmp.path(), 1000, 0});
    for (int i = 0; i < 100; ++i) wal.Append(std::string(100, 'a' + i % 26));
  }
  EXPECT_GE(Segments(tmp.path()).size(), 10u);
  for (const auto& s : Segments(tmp.path())) EXPECT_LE(fs::file_size(s), 1000u);
  const auto got = RecoverAll(tmp.path());
  ASSERT_EQ(got.size(), 100u);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(got[i], std::string(100, 'a' + i % 26));
}

TEST(WalTest, TornTailIsCutAndLaterAppendsGoToANewSegment) {
  TempDir tmp;
  {
    storage::Wal wal({tmp.path(), 1 << 20, 0});
    for (int i = 0; i < 10; ++i) wal.Append("r" + std::to_string(i));
  }
  const std::string seg = Segments(tmp.path()).back();
  const auto size = fs::file_size(seg);
  fs::resize_file(seg, size - 1);  // tear the last record
  {
    storage::Wal wal({tmp.path(), 1 << 20, 0});
    std::vector<std::string> got;
    wal.Recover([&](std::string_view p) {
      got.emplace_back(p);
      return std::nullopt;
    });
    EXPECT_EQ(got.size(), 9u);
    EXPECT_GT(wal.stats().bytes_cut, 0u);
    wal.Append("after");
  }
  EXPECT_EQ(fs::file_size(seg), size - (8 + 2));  // cut back to the last good record
  const auto got = RecoverAll(tmp.path());
  ASSERT_EQ(got.size(), 10u);
  EXPECT_EQ(got.back(), "after");
}

TEST(WalTest, CorruptRecordDetectedByCrc) {
  TempDir tmp;
  {
    storage::Wal wal({tmp.path(), 1 << 20, 0});
    for (int i = 0; i < 5; ++i) wal.Append("payload-" + std::to_string(i));
  }
  const std::string seg = Segments(tmp.path()).back();
  {
    // flip a byte inside the payload of the 4th record: 8 magic + 3 * (8 + 9) + 8 header + 2
    std::fstream f(seg, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(8 + 3 * 17 + 8 + 2);
    f.put('X');
  }
  const auto got = RecoverAll(tmp.path());
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got.back(), "payload-2");
}

TEST(WalTest, WithoutRecoverOldSegmentsAreNotOverwritten) {
  TempDir tmp;
  { storage::Wal({tmp.path(), 1 << 20, 0}).Append("first"); }
  { storage::Wal({tmp.path(), 1 << 20, 0}).Append("second"); }  // no Recover call
  EXPECT_EQ(RecoverAll(tmp.path()), (std::vector<std::string>{"first", "second"}));
}

TEST(WalTest, GarbageSegmentHeaderIsRemoved) {
  TempDir tmp;
  { std::ofstream(tmp / "wal-0000000000000001.seg") << "MTQ"; }
  { std::ofstream(tmp / "unrelated.txt") << "keep me"; }
  EXPECT_TRUE(RecoverAll(tmp.path()).empty());
  EXPECT_FALSE(fs::exists(tmp / "wal-0000000000000001.seg"));
  EXPECT_TRUE(fs::exists(tmp / "unrelated.txt"));
}

TEST(WalTest, BackgroundFlushWithinInterval) {
  TempDir tmp;
  storage::Wal wal({tmp.path(), 1 << 20, 10});
  wal.Append("x");
  for (int i = 0; i < 200 && wal.stats().flushes == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_GE(wal.stats().flushes, 1u);
}

TEST(WalTest, PreambleStartsEverySegment) {
  TempDir tmp;
  int calls = 0;
  {
    storage::Wal wal({tmp.path(), 200, 0});
    wal.SetPreamble([&] { return std::vector<std::string>{"pre" + std::to_string(calls++)}; });
    for (int i = 0; i < 10; ++i) wal.Append(std::string(50, 'x'));
  }
  const auto got = RecoverAll(tmp.path());
  ASSERT_GT(calls, 1);
  EXPECT_EQ(got.size(), 10u + calls);
  EXPECT_EQ(got[0], "pre0");
}

TEST(WalTest, DeletesOnlyClosedFullyEvictedSegments) {
  TempDir tmp;
  storage::Wal wal({tmp.path(), 100, 0});
  // ~4 records of (8 + 16) bytes per segment; task 0 ordinals 0..19
  for (uint64_t i = 0; i < 20; ++i) wal.Append(std::string(16, 'r'), storage::Wal::Key{0, i});
  const size_t before = Segments(tmp.path()).size();
  ASSERT_GE(before, 4u);
  wal.DeleteEvictedSegments({0});  // nothing evicted
  EXPECT_EQ(Segments(tmp.path()).size(), before);
  wal.DeleteEvictedSegments({8});  // ordinals < 8 evicted
  const size_t after = Segments(tmp.path()).size();
  EXPECT_LT(after, before);
  EXPECT_EQ(wal.stats().segments_deleted, before - after);
  wal.DeleteEvictedSegments({1000});  // all evicted: the active segment stays
  EXPECT_EQ(Segments(tmp.path()).size(), 1u);
  // a task missing from the vector counts as live
  wal.Append(std::string(16, 'r'), storage::Wal::Key{3, 0});
  wal.Append(std::string(90, 'r'));  // rotate
  wal.DeleteEvictedSegments({1000});
  EXPECT_EQ(Segments(tmp.path()).size(), 2u);
}

TEST(WalRecordTest, TransitionRoundTrip) {
  const Batch b = testing::MakeBatch(2, 3, 7.f, true);
  const std::string enc = storage::EncodeTransition(9, 1234567890123ull, RowOf(b, 1), true);
  auto rec = storage::DecodeWalRecord(enc);
  ASSERT_TRUE(rec.has_value());
  const auto& w = std::get<storage::WalTransition>(*rec);
  EXPECT_EQ(w.actor, 9u);
  EXPECT_EQ(w.seq, 1234567890123ull);
  EXPECT_TRUE(w.has_prior_q);
  Batch out;
  out.Resize(1);
  out.prior_q.resize(1);
  const TransitionView v = w.View();
  std::copy(v.obs, v.obs + kObsDim, out.obs.begin());
  std::copy(v.action, v.action + kActDim, out.action.begin());
  std::copy(v.next_obs, v.next_obs + kObsDim, out.next_obs.begin());
  out.reward[0] = v.reward;
  out.terminal[0] = v.terminal;
  out.task[0] = v.task;
  out.prior_q[0] = v.prior_q;
  EXPECT_TRUE(testing::RowsEqualBitwise(b, 1, out, 0));
  EXPECT_EQ(out.prior_q[0], b.prior_q[1]);
}

TEST(WalRecordTest, IncarnationAndSeqAccountsRoundTripAndMalformed) {
  const storage::IncarnationStart start{3, 1234567};
  auto rec = storage::DecodeWalRecord(storage::EncodeIncarnation(start));
  ASSERT_TRUE(rec.has_value());
  EXPECT_EQ(std::get<storage::IncarnationStart>(*rec), start);
  storage::SeqAccounts accounts;
  accounts[{1, 10}] = {50, 38, 1, 1};
  accounts[{1, 900}] = {905, 5, 0, 0};
  accounts[{4, 77}] = {77, 0, 0, 0};
  rec = storage::DecodeWalRecord(storage::EncodeSeqAccounts(accounts));
  ASSERT_TRUE(rec.has_value());
  EXPECT_EQ(std::get<storage::SeqAccounts>(*rec), accounts);
  std::string cut = storage::EncodeSeqAccounts(accounts);
  cut.pop_back();
  EXPECT_FALSE(storage::DecodeWalRecord(cut).has_value());
  cut = storage::EncodeIncarnation(start) + "x";
  EXPECT_FALSE(storage::DecodeWalRecord(cut).has_value());
}

TEST(WalRecordTest, HighWaterRoundTripAndMalformed) {
  storage::HighWaterMarks m{{1, 10}, {7, 99}};
  auto rec = storage::DecodeWalRecord(storage::EncodeHighWater(m));
  ASSERT_TRUE(rec.has_value());
  EXPECT_EQ(std::get<storage::HighWaterMarks>(*rec), m);
  EXPECT_FALSE(storage::DecodeWalRecord("").has_value());
  EXPECT_FALSE(storage::DecodeWalRecord(std::string("\x01short", 6)).has_value());
  EXPECT_FALSE(storage::DecodeWalRecord(std::string("\x09", 1)).has_value());
  std::string hw = storage::EncodeHighWater(m);
  hw.pop_back();
  EXPECT_FALSE(storage::DecodeWalRecord(hw).has_value());
}

}  // namespace
}  // namespace mtq::storage
