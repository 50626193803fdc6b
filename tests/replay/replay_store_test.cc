#include "replay_server/replay_store.h"

#include <cmath>
#include <set>
#include <thread>

#include <gtest/gtest.h>

#include "core/wire_codec.h"
#include "idl/config.pb.h"
#include "tests/common/batches.h"

namespace mtq::replay {
namespace {

using std::chrono::milliseconds;
using testing::BatchesEqualBitwise;
using testing::MakeBatch;
using testing::RowsEqualBitwise;
using testing::TempDir;

ReplayStore::Options SmallOptions(int tasks = 3, int64_t capacity = 100) {
  ReplayStore::Options o;
  o.num_tasks = tasks;
  o.capacity_per_task = capacity;
  o.min_size_to_sample = 1;
  o.samples_per_insert = 0;
  o.error_buffer = 0;
  o.seed = 5;
  o.max_batch = 1000;
  return o;
}

TEST(ReplayStoreTest, InsertSampleOnline) {
  ReplayStore store(SmallOptions());
  EXPECT_EQ(store.Insert(1, 0, MakeBatch(10, 0, 0.f)).accepted, 10);
  EXPECT_EQ(store.Insert(1, 10, MakeBatch(10, 2, 100.f)).accepted, 10);
  Batch out;
  ASSERT_TRUE(store.Sample(TableKind::kOnline, 64, &out));
  EXPECT_EQ(out.size, 64);
  EXPECT_TRUE(out.prior_q.empty());
  for (int i = 0; i < out.size; ++i) {
    ASSERT_TRUE(out.task[i] == 0 || out.task[i] == 2);
    EXPECT_EQ(out.obs[static_cast<size_t>(i) * kObsDim + 1], out.task[i]);  // row intact
  }
  const auto s = store.stats();
  EXPECT_EQ(s.online_size, (std::vector<int64_t>{10, 0, 10}));
  EXPECT_EQ(s.inserts, 20u);
  EXPECT_EQ(s.samples, 64u);
  EXPECT_EQ(s.actors, 1u);
}

TEST(ReplayStoreTest, SampleEmptyReturnsFalse) {
  ReplayStore store(SmallOptions());
  Batch out;
  EXPECT_FALSE(store.Sample(TableKind::kOnline, 8, &out));
  EXPECT_EQ(out.size, 0);
  EXPECT_FALSE(store.Sample(TableKind::kPrior, 8, &out));
  EXPECT_FALSE(store.Sample(TableKind::kMixed, 8, &out));
  store.Insert(0, 0, MakeBatch(1, 1, 0.f));
  EXPECT_FALSE(store.Sample(TableKind::kOnline, 8, &out, /*task=*/0));
  EXPECT_TRUE(store.Sample(TableKind::kOnline, 8, &out, /*task=*/1));
  // hostile requests: refused, counted, no allocation
  EXPECT_FALSE(store.Sample(TableKind::kOnline, 0, &out));
  EXPECT_FALSE(store.Sample(TableKind::kOnline, -3, &out));
  EXPECT_FALSE(store.Sample(TableKind::kOnline, 2000000000, &out));
  EXPECT_FALSE(store.Sample(TableKind::kOnline, 8, &out, /*task=*/99));
  EXPECT_EQ(store.AwaitSample(TableKind::kOnline, 2000000000, milliseconds(1), &out),
            ReplayStore::SampleStatus::kEmpty);
  EXPECT_EQ(store.stats().bad_sample_requests, 5u);
}

TEST(ReplayStoreTest, TaskBalancedDespiteUnequalSizes) {
  ReplayStore store(SmallOptions(2, 1000));
  store.Insert(0, 0, MakeBatch(1000, 0, 0.f));
  store.Insert(1, 0, MakeBatch(10, 1, 0.f));
  Batch out;
  ASSERT_TRUE(store.Sample(TableKind::kOnline, 20000, &out));
  int task1 = 0;
  std::set<float> seen1;
  for (int i = 0; i < out.size; ++i) {
    if (out.task[i] == 1) {
      ++task1;
      seen1.insert(out.obs[static_cast<size_t>(i) * kObsDim]);
    }
  }
  EXPECT_NEAR(task1, 10000, 400);  // half the draws, not 1%
  EXPECT_EQ(seen1.size(), 10u);    // uniform over its items
}

TEST(ReplayStoreTest, DeterministicForASeed) {
  Batch a, b;
  for (Batch* out : {&a, &b}) {
    ReplayStore store(SmallOptions());
    store.Insert(0, 0, MakeBatch(50, 0, 0.f));
    store.Insert(0, 50, MakeBatch(50, 1, 100.f));
    store.Sample(TableKind::kOnline, 128, out);
  }
  EXPECT_TRUE(BatchesEqualBitwise(a, b));
}

TEST(ReplayStoreTest, FifoCapacityPerTask) {
  ReplayStore store(SmallOptions(1, 5));
  store.Insert(0, 0, MakeBatch(8, 0, 0.f));
  const Batch c = store.Contents(TableKind::kOnline);
  ASSERT_EQ(c.size, 5);
  EXPECT_EQ(c.obs[0], 3.f);  // items 0..2 evicted
  EXPECT_EQ(store.stats().evictions, 3u);
}

TEST(ReplayStoreTest, DedupeBySequenceNumber) {
  ReplayStore store(SmallOptions());
  const Batch b = MakeBatch(10, 0, 0.f);
  EXPECT_EQ(store.Insert(7, 100, b).accepted, 10);  // seqs 100..109
  // resend: all duplicates
  auto r = store.Insert(7, 100, b);
  EXPECT_EQ(r.accepted, 0);
  EXPECT_EQ(r.duplicates, 10);
  // overlap 105..114: only the unseen suffix 110..114 goes in
  r = store.Insert(7, 105, MakeBatch(10, 0, 1000.f));
  EXPECT_EQ(r.accepted, 5);
  EXPECT_EQ(r.duplicates, 5);
  const Batch c = store.Contents(TableKind::kOnline);
  ASSERT_EQ(c.size, 15);
  EXPECT_EQ(c.obs[static_cast<size_t>(10) * kObsDim], 1005.f);  // seq 110 = row 5 of the batch
  // another actor has its own sequence
  EXPECT_EQ(store.Insert(8, 100, b).accepted, 10);
  // older seqs (out of order) are dropped as duplicates too
  EXPECT_EQ(store.Insert(7, 0, MakeBatch(3, 0, 0.f)).duplicates, 3);
  // a gap is accepted and counted
  EXPECT_EQ(store.Insert(7, 200, MakeBatch(1, 0, 0.f)).accepted, 1);
  const auto s = store.stats();
  EXPECT_EQ(s.drops.at(drop::kDuplicates), 18u);
  EXPECT_EQ(s.seq_gaps, 200u - 115u);  // first contact (actor 8 at 100) is no gap
  EXPECT_EQ(store.NextSeq(7), 201u);
  EXPECT_EQ(store.NextSeq(99), 0u);
}

TEST(ReplayStoreTest, MalformedDataCountedAndDropped) {
  ReplayStore store(SmallOptions());
  Batch bad = MakeBatch(4, 0, 0.f);
  bad.obs.resize(3 * kObsDim);
  EXPECT_EQ(store.Insert(1, 0, bad).accepted, 0);  // wrong dims
  bad = MakeBatch(4, 0, 0.f);
  bad.action.push_back(1.f);
  store.Insert(1, 0, bad);  // wrong dims
  bad = MakeBatch(4, 0, 0.f);
  bad.prior_q.resize(2);
  store.Insert(1, 0, bad);  // wrong dims
  Batch empty;
  store.Insert(1, 0, empty);  // absurd: size 0
  Batch neg = MakeBatch(1, 0, 0.f);
  neg.size = -5;
  store.Insert(1, 0, neg);                           // absurd
  store.Insert(1, 0, MakeBatch(1001, 0, 0.f));       // absurd: > max_batch
  store.Insert(1, ~0ull - 1, MakeBatch(4, 0, 0.f));  // absurd: seq overflow

  Batch mixed = MakeBatch(6, 0, 0.f);
  mixed.obs[static_cast<size_t>(1) * kObsDim + 3] = std::nanf("");
  mixed.next_obs[static_cast<size_t>(2) * kObsDim] = INFINITY;
  mixed.reward[3] = -INFINITY;
  mixed.task[4] = 3;  // num_tasks = 3
  mixed.task[5] = -1;
  auto r = store.Insert(1, 0, mixed);
  EXPECT_EQ(r.accepted, 1);
  EXPECT_EQ(r.dropped, 5);
  // dropped seqs are consumed: a resend of the batch is all duplicates
  EXPECT_EQ(store.Insert(1, 0, mixed).duplicates, 6);

  const DropTally& d = store.drops();
  EXPECT_EQ(d.Count(drop::kWrongDims), 3u);
  EXPECT_EQ(d.Count(drop::kAbsurdLength), 4u);
  EXPECT_EQ(d.Count(drop::kNonFinite), 3u);
  EXPECT_EQ(d.Count(drop::kUnknownTask), 2u);
  EXPECT_EQ(d.Count(drop::kDuplicates), 6u);
  EXPECT_EQ(d.Total(), 18u);
  EXPECT_EQ(store.stats().online_size[0], 1);
}

// A seq far past the clock would raise the actor's high-water mark above
// every real one (its later batches all "duplicates"): refused and counted,
// and the actor's real batches still land.
TEST(ReplayStoreTest, ASeqFarPastTheClockIsRefusedAndLocksNothingOut) {
  ReplayStore store(SmallOptions());
  const uint64_t now = RestartSafeSeqBase();
  EXPECT_EQ(store.Insert(1, now, MakeBatch(4, 0, 0.f)).accepted, 4);  // the control
  EXPECT_EQ(store.Insert(1, ~0ull - 100, MakeBatch(4, 0, 0.f)).dropped, 4);
  EXPECT_EQ(store.Insert(1, now + (uint64_t{1} << 45), MakeBatch(4, 0, 0.f)).dropped, 4);
  EXPECT_EQ(store.drops().Count(drop::kImplausibleSeq), 2u);
  EXPECT_EQ(store.Insert(1, now + 4, MakeBatch(4, 0, 0.f)).accepted, 4);
  EXPECT_EQ(store.NextSeq(1), now + 8);
  // Within the horizon (days of clock skew ahead) is a real actor's.
  EXPECT_EQ(store.Insert(2, now + (uint64_t{1} << 40), MakeBatch(2, 0, 0.f)).accepted, 2);
}

TEST(ReplayStoreTest, PriorAndMixedSampling) {
  ReplayStore store(SmallOptions(2, 100));
  Batch prior = MakeBatch(30, 0, 5000.f, true);
  store.LoadPrior(prior);
  Batch out;
  ASSERT_TRUE(store.Sample(TableKind::kPrior, 50, &out));
  ASSERT_EQ(out.prior_q.size(), 50u);
  for (int i = 0; i < out.size; ++i) EXPECT_GE(out.obs[static_cast<size_t>(i) * kObsDim], 5000.f);
  EXPECT_FALSE(store.Sample(TableKind::kPrior, 5, &out, /*task=*/1));
  EXPECT_FALSE(store.Sample(TableKind::kOnline, 5, &out));

  store.Insert(0, 0, MakeBatch(10, 0, 0.f));   // online task 0: 10 items
  store.Insert(0, 10, MakeBatch(10, 1, 0.f));  // online task 1: 10 items, no prior
  ASSERT_TRUE(store.Sample(TableKind::kMixed, 40000, &out));
  int prior_hits = 0, task0 = 0;
  for (int i = 0; i < out.size; ++i) {
    if (out.task[i] == 0) {
      ++task0;
      if (out.obs[static_cast<size_t>(i) * kObsDim] >= 5000.f) {
        ++prior_hits;
        EXPECT_GT(out.prior_q[i], 0.f);
      } else {
        EXPECT_EQ(out.prior_q[i], 0.f);  // online items carry no prior_q here
      }
    }
  }
  EXPECT_NEAR(task0, 20000, 600);
  // task 0 mixes 30 prior + 10 online uniformly: 3/4 prior
  EXPECT_NEAR(static_cast<double>(prior_hits) / task0, 0.75, 0.02);
  // single-life use: mixed restricted to one task
  ASSERT_TRUE(store.Sample(TableKind::kMixed, 100, &out, 1));
  for (int i = 0; i < out.size; ++i) EXPECT_EQ(out.task[i], 1);

  Batch bad = MakeBatch(2, 5, 0.f);
  EXPECT_THROW(store.LoadPrior(bad), storage::DatasetError);
}

TEST(ReplayStoreTest, UniformSamplingWeighsTasksByTheirItems) {
  ReplayStore store(SmallOptions(2, 100));
  store.LoadPrior(MakeBatch(30, 0, 5000.f, true));  // task 0: 30 prior items
  store.Insert(0, 0, MakeBatch(10, 1, 0.f));        // task 1: 10 online items
  Batch out;
  ASSERT_TRUE(store.Sample(TableKind::kUniform, 40000, &out));
  int task0 = 0;
  for (int i = 0; i < out.size; ++i) task0 += out.task[i] == 0;
  // 30 of the 40 items are task 0's (task-balanced "mixed" would give one half).
  EXPECT_NEAR(static_cast<double>(task0) / out.size, 0.75, 0.02);
  EXPECT_EQ(ParseTableKind("uniform"), TableKind::kUniform);
  EXPECT_STREQ(TableKindName(TableKind::kUniform), "uniform");
}

TEST(ReplayStoreTest, ExportThenLoadIsIdentical) {
  TempDir tmp;
  ReplayStore a(SmallOptions(3, 20));
  a.Insert(0, 0, MakeBatch(25, 0, 0.f));  // wraps the ring
  a.Insert(0, 25, MakeBatch(7, 2, 100.f));
  a.ExportOnline(tmp / "prior.mtqds", {{"run", "t"}});
  const storage::Dataset ds = storage::ReadDataset(tmp / "prior.mtqds");
  EXPECT_EQ(ds.meta.at("source"), "online");
  EXPECT_EQ(ds.meta.at("num_tasks"), "3");
  EXPECT_EQ(ds.meta.at("run"), "t");
  const Batch online = a.Contents(TableKind::kOnline);
  EXPECT_TRUE(BatchesEqualBitwise(online, ds.data));

  ReplayStore::Options o = SmallOptions(3, 20);
  o.prior_dataset = tmp / "prior.mtqds";
  ReplayStore b(o);
  EXPECT_TRUE(BatchesEqualBitwise(online, b.Contents(TableKind::kPrior)));
  EXPECT_EQ(b.stats().prior_size, (std::vector<int64_t>{20, 0, 7}));

  o.prior_dataset = tmp / "nope.mtqds";
  EXPECT_THROW(ReplayStore c(o), storage::DatasetError);
}

// An export over max_export_bytes, or one that would eat into the disk's
// reserve, is refused before a byte is written; the control, the same rows
// under both limits, is written.
TEST(ReplayStoreTest, AnExportTooBigForItsLimitOrTheDiskWritesNothing) {
  TempDir tmp;
  ReplayStore::Options o = SmallOptions(3, 20);
  const uint64_t rows_bytes = 20 * (4 * (2 * kObsDim + kActDim + 2) + 5);
  o.max_export_bytes = rows_bytes - 1;
  ReplayStore limited(o);
  limited.Insert(0, 0, MakeBatch(20, 0, 0.f));
  EXPECT_THROW(limited.ExportOnline(tmp / "big.mtqd"), std::runtime_error);
  o.max_export_bytes = rows_bytes;
  o.export_reserve_bytes = uint64_t{1} << 62;  // more than any disk has free
  ReplayStore reserved(o);
  reserved.Insert(0, 0, MakeBatch(20, 0, 0.f));
  try {
    reserved.ExportOnline(tmp / "big.mtqd");
    FAIL() << "exported past the disk's reserve";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("kept in reserve"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(tmp / "big.mtqd"));
  o.export_reserve_bytes = 0;
  ReplayStore fits(o);
  fits.Insert(0, 0, MakeBatch(20, 0, 0.f));
  fits.ExportOnline(tmp / "big.mtqd");
  EXPECT_EQ(storage::ReadDataset(tmp / "big.mtqd").data.size, 20);
}

TEST(ReplayStoreTest, AwaitSampleFollowsRateLimiter) {
  ReplayStore::Options o = SmallOptions(2, 1000);
  o.min_size_to_sample = 10;
  o.samples_per_insert = 2;
  o.error_buffer = 8;  // window [12, 28] over diff = 2*inserts - samples
  ReplayStore store(o);
  Batch out;
  EXPECT_EQ(store.AwaitSample(TableKind::kOnline, 4, milliseconds(10), &out),
            ReplayStore::SampleStatus::kTimeout);
  store.Insert(0, 0, MakeBatch(10, 0, 0.f));  // diff 20
  EXPECT_EQ(store.AwaitSample(TableKind::kOnline, 8, milliseconds(10), &out),
            ReplayStore::SampleStatus::kOk);  // diff 12
  EXPECT_EQ(out.size, 8);
  EXPECT_EQ(store.AwaitSample(TableKind::kMixed, 1, milliseconds(10), &out),
            ReplayStore::SampleStatus::kTimeout);
  // prior is not rate limited (but empty here)
  EXPECT_EQ(store.AwaitSample(TableKind::kPrior, 1, milliseconds(10), &out),
            ReplayStore::SampleStatus::kEmpty);
  EXPECT_TRUE(store.rate_limiter().CanInsert(4));   // would be 20
  EXPECT_FALSE(store.rate_limiter().CanInsert(9));  // would be 30
  std::thread t([&] {
    std::this_thread::sleep_for(milliseconds(20));
    store.Insert(0, 10, MakeBatch(1, 1, 0.f));  // diff 14
  });
  EXPECT_EQ(store.AwaitSample(TableKind::kOnline, 2, milliseconds(5000), &out),
            ReplayStore::SampleStatus::kOk);
  t.join();
  std::thread waiter([&] {
    EXPECT_EQ(store.AwaitSample(TableKind::kOnline, 100, milliseconds(10000), &out),
              ReplayStore::SampleStatus::kCancelled);
  });
  std::this_thread::sleep_for(milliseconds(20));
  store.Shutdown();
  waiter.join();
}

TEST(ReplayStoreTest, DemoRowsLeadTheBatchAndComeFromTheDemoTable) {
  ReplayStore store(SmallOptions());
  Batch demos = MakeBatch(20, 0, 9000.f);  // obs[0] >= 9000 marks a demo row
  const Batch more = MakeBatch(20, 2, 9100.f);
  demos.Resize(40);
  for (int i = 0; i < 20; ++i) CopyItem(more, i, &demos, 20 + i);
  store.LoadDemos(demos);
  store.Insert(0, 0, MakeBatch(30, 1, 0.f));  // online: task 1 only
  Batch out;
  ASSERT_TRUE(store.Sample(TableKind::kOnline, 64, &out, -1, /*demo_n=*/24));
  EXPECT_EQ(out.demo_count, 24);
  std::set<int> demo_tasks;
  for (int i = 0; i < out.size; ++i) {
    const bool demo_row = out.obs[static_cast<size_t>(i) * kObsDim] >= 9000.f;
    EXPECT_EQ(demo_row, i < 24) << i;
    if (demo_row) demo_tasks.insert(out.task[i]);
    if (!demo_row) {
      EXPECT_EQ(out.task[i], 1);
    }
  }
  EXPECT_EQ(demo_tasks, (std::set<int>{0, 2})) << "task-balanced over the demo table";
  // the demo table alone, and a task filter that reaches into it
  ASSERT_TRUE(store.Sample(TableKind::kDemo, 16, &out, /*task=*/2));
  EXPECT_EQ(out.demo_count, 16);
  for (int i = 0; i < out.size; ++i) EXPECT_EQ(out.task[i], 2);
  EXPECT_FALSE(store.Sample(TableKind::kDemo, 16, &out, /*task=*/1)) << "task 1 has no demos";
  const auto s = store.stats();
  EXPECT_EQ(s.demo_size, (std::vector<int64_t>{20, 0, 20}));
  // demo rows ask for no more than the batch
  ASSERT_TRUE(store.Sample(TableKind::kOnline, 8, &out, -1, 100));
  EXPECT_EQ(out.demo_count, 8);
  EXPECT_FALSE(store.Sample(TableKind::kOnline, 8, &out, -1, -1)) << "negative demo rows";
}

TEST(ReplayStoreTest, WithoutADemoTableDemoRowsAreOnlineRows) {
  ReplayStore store(SmallOptions());
  store.Insert(0, 0, MakeBatch(30, 1, 0.f));
  Batch out;
  ASSERT_TRUE(store.Sample(TableKind::kOnline, 16, &out, -1, 8));
  EXPECT_EQ(out.demo_count, 0);
  EXPECT_FALSE(store.Sample(TableKind::kDemo, 16, &out));
}

TEST(ReplayStoreTest, DemoTableIsNotRateLimitedAndIsExported) {
  const TempDir dir;
  ReplayStore::Options o = SmallOptions(2, 1000);
  o.min_size_to_sample = 10;
  o.samples_per_insert = 2;
  o.error_buffer = 8;
  ReplayStore store(o);
  store.LoadDemos(MakeBatch(12, 1, 9000.f, true));
  Batch out;
  // nothing online yet: the warm start's draws from the demo table are served anyway
  EXPECT_EQ(store.AwaitSample(TableKind::kDemo, 4, milliseconds(10), &out),
            ReplayStore::SampleStatus::kOk);
  EXPECT_EQ(store.AwaitSample(TableKind::kOnline, 4, milliseconds(10), &out, -1, 2),
            ReplayStore::SampleStatus::kTimeout);
  store.Insert(0, 0, MakeBatch(10, 0, 0.f));
  const std::string path = dir.path() + "/export.mtqd";
  store.ExportOnline(path);
  const storage::Dataset ds = storage::ReadDataset(path);
  ASSERT_EQ(ds.data.size, 22);
  EXPECT_EQ(ds.meta.at("demo_transitions"), "12");
  for (int i = 0; i < 12; ++i) EXPECT_GE(ds.data.obs[static_cast<size_t>(i) * kObsDim], 9000.f);
  ASSERT_EQ(ds.data.prior_q.size(), 22u) << "the demos' prior_q, zeros for the online rows";
  EXPECT_EQ(ds.data.prior_q[21], 0.f);
}

TEST(ReplayStoreTest, ConcurrentInsertAndSample) {
  ReplayStore store(SmallOptions(4, 500));
  std::vector<std::thread> actors;
  for (uint32_t a = 0; a < 4; ++a) {
    actors.emplace_back([&store, a] {
      for (int k = 0; k < 50; ++k) {
        store.Insert(a, static_cast<uint64_t>(k) * 20, MakeBatch(20, static_cast<int>(a), 0.f));
        // and a resend of the same batch
        store.Insert(a, static_cast<uint64_t>(k) * 20, MakeBatch(20, static_cast<int>(a), 0.f));
      }
    });
  }
  std::thread learner([&] {
    Batch out;
    for (int k = 0; k < 200; ++k) store.Sample(TableKind::kOnline, 32, &out);
  });
  for (auto& t : actors) t.join();
  learner.join();
  const auto s = store.stats();
  EXPECT_EQ(s.inserts, 4000u);
  EXPECT_EQ(s.drops.at(drop::kDuplicates), 4000u);
  EXPECT_EQ(s.online_size, (std::vector<int64_t>{500, 500, 500, 500}));
}

TEST(ReplayStoreTest, OptionsFromConfig) {
  mtq::config::ReplayConfig c;
  c.set_capacity_per_task(1234);
  c.set_flush_interval_ms(50);
  auto o = ReplayStore::FromConfig(c, 7, "/tmp/run", 9);
  EXPECT_EQ(o.num_tasks, 7);
  EXPECT_EQ(o.capacity_per_task, 1234);
  EXPECT_EQ(o.min_size_to_sample, 1000);
  EXPECT_DOUBLE_EQ(o.samples_per_insert, 256);
  EXPECT_EQ(o.wal_dir, "/tmp/run/replay_wal");
  EXPECT_EQ(o.flush_interval_ms, 50);
  EXPECT_EQ(o.segment_bytes, 64ull << 20);
  EXPECT_EQ(o.max_batch, 10000);
  c.set_persist(false);
  EXPECT_EQ(ReplayStore::FromConfig(c, 7, "/tmp/run", 9).wal_dir, "");
}

TEST(ReplayStoreTest, TableKindNames) {
  for (auto k : {TableKind::kOnline, TableKind::kPrior, TableKind::kMixed}) {
    EXPECT_EQ(ParseTableKind(TableKindName(k)), k);
  }
  EXPECT_FALSE(ParseTableKind("offline").has_value());
}

}  // namespace
}  // namespace mtq::replay
