// ReplayStore + Wal: crash (SIGKILL in a forked child), recovery, dedupe
// state across restarts, bounded disk.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "core/json.h"
#include "replay_server/replay_store.h"
#include "tests/common/batches.h"

namespace mtq::replay {
namespace {

namespace fs = std::filesystem;
using testing::BatchesEqualBitwise;
using testing::MakeBatch;
using testing::TempDir;

ReplayStore::Options WalOptions(const std::string& dir, int flush_ms = 60000) {
  ReplayStore::Options o;
  o.num_tasks = 2;
  o.capacity_per_task = 10000;
  o.min_size_to_sample = 1;
  o.samples_per_insert = 1;
  o.error_buffer = 100;
  o.wal_dir = dir;
  o.flush_interval_ms = flush_ms;
  return o;
}

// One task, `capacity` items, 4 KiB segments (~11 transitions each): the
// segment-level tests, where rotations fall inside a batch.
ReplayStore::Options SmallSegmentOptions(const std::string& dir, int64_t capacity) {
  ReplayStore::Options o = WalOptions(dir);
  o.num_tasks = 1;
  o.capacity_per_task = capacity;
  o.segment_bytes = 4096;
  return o;
}

// Runs fn in a child process that then dies by SIGKILL (no destructors, no
// stdio flush): what a kill -9 leaves on disk. fn must leak what it creates
// (a destructor would flush before the kill).
template <typename Fn>
void RunThenKill9(Fn fn) {
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    try {
      fn();
    } catch (...) {
      ::_exit(3);
    }
    ::kill(::getpid(), SIGKILL);
    ::_exit(4);  // not reached
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "child exited with " << WEXITSTATUS(status);
  ASSERT_EQ(WTERMSIG(status), SIGKILL);
}

std::vector<std::string> SegmentFiles(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".seg") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

// The seq of each online row, from obs[0] = tag + i with tag = first seq.
std::vector<float> Seqs(const Batch& b) {
  std::vector<float> out;
  for (int i = 0; i < b.size; ++i) out.push_back(b.obs[static_cast<size_t>(i) * kObsDim]);
  return out;
}

TEST(PersistenceTest, Kill9LosesExactlyTheUnflushedAndDedupeSurvives) {
  TempDir tmp;
  const std::string wal = tmp / "wal";
  const int flushed = 300, unflushed = 50;
  RunThenKill9([&] {
    auto& store = *new ReplayStore(WalOptions(wal));
    for (int k = 0; k < flushed; k += 30) {
      store.Insert(1, k, MakeBatch(30, (k / 30) % 2, static_cast<float>(k)));
    }
    store.Flush();
    store.Insert(1, flushed,
                 MakeBatch(unflushed, 0, static_cast<float>(flushed)));  // in the buffer
  });
  // and a torn partial record at the tail, as a write cut mid-record leaves
  {
    const std::string seg = SegmentFiles(wal).back();
    FILE* f = std::fopen(seg.c_str(), "ab");
    const char torn[] = {0x63, 0x01, 0, 0, 0x12, 0x34, 0x56, 0x78, 1, 2, 3};
    std::fwrite(torn, 1, sizeof(torn), f);
    std::fclose(f);
  }
  ReplayStore store(WalOptions(wal));
  auto s = store.stats();
  EXPECT_EQ(s.recovered, static_cast<uint64_t>(flushed));
  EXPECT_EQ(s.online_size[0] + s.online_size[1], flushed);
  EXPECT_GT(s.wal.bytes_cut, 0u);
  const Batch c = store.Contents(TableKind::kOnline);
  const auto seqs = Seqs(c);
  EXPECT_EQ(std::set<float>(seqs.begin(), seqs.end()).size(), seqs.size());  // no duplicates
  EXPECT_EQ(store.NextSeq(1), static_cast<uint64_t>(flushed));
  EXPECT_GE(s.limiter.inserts, flushed);
  // the actor resends everything: the flushed part is dropped, the lost tail accepted
  auto r = store.Insert(1, 0, MakeBatch(flushed + unflushed, 0, 0.f));
  EXPECT_EQ(r.duplicates, flushed);
  EXPECT_EQ(r.accepted, unflushed);
  // recovered rows are bitwise what was sent (task 0's table starts with batch k = 0)
  const Batch expect = MakeBatch(30, 0, 0.f);
  for (int i = 0; i < 30; ++i) EXPECT_TRUE(testing::RowsEqualBitwise(expect, i, c, i)) << i;
}

TEST(PersistenceTest, TruncatedLastRecordIsCutOff) {
  TempDir tmp;
  const std::string wal = tmp / "wal";
  RunThenKill9([&] {
    auto& store = *new ReplayStore(WalOptions(wal));
    store.Insert(3, 0, MakeBatch(20, 1, 0.f));
    store.Flush();
  });
  const std::string seg = SegmentFiles(wal).back();
  fs::resize_file(seg, fs::file_size(seg) - 5);  // tear the last flushed record
  {
    ReplayStore store(WalOptions(wal));
    EXPECT_EQ(store.stats().recovered, 19u);
    EXPECT_EQ(store.NextSeq(3), 19u);
    // the cut one is accepted when resent, the rest are duplicates
    auto r = store.Insert(3, 0, MakeBatch(20, 1, 0.f));
    EXPECT_EQ(r.accepted, 1);
    EXPECT_EQ(r.duplicates, 19);
  }
  // clean restart: everything once
  ReplayStore store(WalOptions(wal));
  EXPECT_EQ(store.stats().recovered, 20u);
  const auto seqs = Seqs(store.Contents(TableKind::kOnline));
  EXPECT_EQ(seqs, Seqs(MakeBatch(20, 1, 0.f)));
}

TEST(PersistenceTest, BackgroundFlushBoundsTheLoss) {
  TempDir tmp;
  const std::string wal = tmp / "wal";
  const int before = 200;
  RunThenKill9([&] {
    auto& store = *new ReplayStore(WalOptions(wal, /*flush_ms=*/10));
    store.Insert(1, 0, MakeBatch(before, 0, 0.f));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // > flush interval
    store.Insert(1, before, MakeBatch(20, 0, static_cast<float>(before)));
  });
  ReplayStore store(WalOptions(wal));
  const auto n = store.stats().recovered;
  EXPECT_GE(n, static_cast<uint64_t>(before));  // older than one interval: durable
  EXPECT_LE(n, static_cast<uint64_t>(before + 20));
  EXPECT_EQ(store.NextSeq(1), n);  // a prefix, no holes
}

TEST(PersistenceTest, RestartRestoresTablesBitwiseAcrossRestarts) {
  TempDir tmp;
  const std::string wal = tmp / "wal";
  Batch before;
  {
    ReplayStore::Options o = WalOptions(wal);
    o.capacity_per_task = 15;  // FIFO wraps
    ReplayStore store(o);
    store.Insert(1, 0, MakeBatch(20, 0, 0.f, true));
    store.Insert(2, 0, MakeBatch(7, 1, 500.f, true));
    before = store.Contents(TableKind::kOnline);
  }
  for (int round = 0; round < 2; ++round) {
    ReplayStore::Options o = WalOptions(wal);
    o.capacity_per_task = 15;
    ReplayStore store(o);
    EXPECT_TRUE(BatchesEqualBitwise(before, store.Contents(TableKind::kOnline))) << round;
    EXPECT_EQ(store.NextSeq(1), 20u);
    EXPECT_EQ(store.NextSeq(2), 7u);
  }
}

TEST(PersistenceTest, EvictedSegmentsAreDeletedAndMarksSurvive) {
  TempDir tmp;
  const std::string wal = tmp / "wal";
  auto options = [&] { return SmallSegmentOptions(wal, 50); };
  Batch before;
  {
    ReplayStore store(options());
    store.Insert(1, 0, MakeBatch(100, 0, 0.f));  // actor 1: all evicted below
    for (int k = 0; k < 20; ++k) {
      store.Insert(2, static_cast<uint64_t>(k) * 50, MakeBatch(50, 0, 1000.f + 50 * k));
    }
    const auto s = store.stats();
    EXPECT_GT(s.wal.segments_deleted, 0u);
    // live segments: the 50 live items (~5 segments) plus the partially evicted one
    EXPECT_LE(s.wal.live_segments, 8u);
    before = store.Contents(TableKind::kOnline);
  }
  EXPECT_LE(SegmentFiles(wal).size(), 8u);
  ReplayStore store(options());
  EXPECT_TRUE(BatchesEqualBitwise(before, store.Contents(TableKind::kOnline)));
  // actor 1's records are gone from disk, its high-water mark is not
  EXPECT_EQ(store.NextSeq(1), 100u);
  EXPECT_EQ(store.Insert(1, 0, MakeBatch(100, 0, 0.f)).duplicates, 100);
  EXPECT_EQ(store.NextSeq(2), 1000u);
}

// The loss count of a soak: a table small enough to evict, a kill -9 of the
// store, a restart, a second actor incarnation. Evictions (and the WAL
// segments deleted with them) are not losses; the ledger counts what was
// accepted ever, and a gap only where an incarnation's seqs were never
// received.
TEST(PersistenceTest, TheSeqLedgerCountsEvictionsAndNoGapsAcrossAKill) {
  TempDir tmp;
  const std::string wal = tmp / "wal";
  auto options = [&] { return SmallSegmentOptions(wal, 50); };
  constexpr uint64_t kFirst = 1000, kSecond = 900000;
  RunThenKill9([&] {
    auto& store = *new ReplayStore(options());
    for (uint64_t k = 0; k < 400; k += 40) {
      store.Insert(1, kFirst + k, MakeBatch(40, 0, static_cast<float>(k)), kFirst);
    }
    store.Flush();
  });
  {
    ReplayStore store(options());
    const auto s = store.stats();
    EXPECT_LT(s.recovered, 400u) << "the test needs segments deleted with their evicted rows";
    Json j = store.SeqAccounting();
    EXPECT_EQ(j.at("accepted"), 400) << j.dump();
    EXPECT_EQ(j.at("gaps"), 0) << j.dump();
    EXPECT_EQ(j.at("evicted"), 350) << j.dump();
    EXPECT_EQ(s.online_size[0], 50);
    // The actor restarts: a new incarnation, no gap between the two; then
    // one batch of it is lost on the way.
    store.Insert(1, kSecond, MakeBatch(40, 0, 0.f), kSecond);
    store.Insert(1, kSecond + 80, MakeBatch(40, 0, 0.f), kSecond);
    j = store.SeqAccounting();
    EXPECT_EQ(j.at("accepted"), 480) << j.dump();
    EXPECT_EQ(j.at("gaps"), 40) << j.dump();
    ASSERT_EQ(j.at("incarnations").size(), 2u) << j.dump();
    EXPECT_EQ(j.at("incarnations")[1].at("first_seq"), kSecond);
    EXPECT_EQ(j.at("incarnations")[1].at("gaps"), 40);
  }
  // After a clean restart too (the preamble and the records agree).
  ReplayStore store(options());
  const Json j = store.SeqAccounting();
  EXPECT_EQ(j.at("accepted"), 480) << j.dump();
  EXPECT_EQ(j.at("gaps"), 40) << j.dump();
  EXPECT_EQ(j.at("evicted"), 430) << j.dump();
}

// One WAL append fails and the next would succeed (a transient I/O error;
// here the next segment's name is taken, so exactly one rotation fails): the
// row is not stored and neither is the rest of its batch, whose mark stays
// before them; the same batch again stores exactly those. Before, the rows
// after the failed one were taken, the mark moved past it, and the retry
// found it a duplicate: lost for good.
TEST(PersistenceTest, AWalErrorTakesNothingAfterItAndTheRetryStoresTheRest) {
  TempDir tmp;
  const std::string wal = tmp / "wal";
  auto options = [&] { return SmallSegmentOptions(wal, 1000); };
  {
    ReplayStore store(options());
    ASSERT_EQ(store.Insert(1, 0, MakeBatch(30, 0, 0.f)).accepted, 30);
    // wal-<16 digits>.seg: the next index after the newest segment.
    const std::string newest = fs::path(SegmentFiles(wal).back()).stem().string();
    char next_name[64];
    std::snprintf(next_name, sizeof(next_name), "wal-%016llu.seg",
                  std::stoull(newest.substr(4)) + 1);
    const fs::path blocker = fs::path(wal) / next_name;
    fs::create_directory(blocker);  // O_EXCL creation of that segment fails once
    const Batch next = MakeBatch(30, 0, 30.f);
    const InsertResult failed = store.Insert(1, 30, next);
    fs::remove(blocker);  // before recovery reads the folder
    EXPECT_TRUE(failed.wal_failed);
    EXPECT_LT(failed.accepted, 30);
    EXPECT_EQ(failed.dropped, 1);
    EXPECT_EQ(store.NextSeq(1), 30u + static_cast<uint64_t>(failed.accepted));
    const InsertResult retry = store.Insert(1, 30, next);
    EXPECT_FALSE(retry.wal_failed);
    EXPECT_EQ(retry.duplicates, failed.accepted);
    EXPECT_EQ(retry.accepted, 30 - failed.accepted);
    EXPECT_EQ(store.stats().inserts, 60u);
  }
  ReplayStore store(options());
  std::vector<float> expect;
  for (int i = 0; i < 60; ++i) expect.push_back(static_cast<float>(i));
  EXPECT_EQ(Seqs(store.Contents(TableKind::kOnline)), expect);
  EXPECT_EQ(store.NextSeq(1), 60u);
}

TEST(PersistenceTest, ConcurrentInsertsWithFastFlushAndRotationRecoverExactlyOnce) {
  TempDir tmp;
  const std::string wal = tmp / "wal";
  auto options = [&] {
    ReplayStore::Options o = WalOptions(wal, /*flush_ms=*/1);
    o.num_tasks = 4;
    o.segment_bytes = 16 << 10;  // many rotations
    return o;
  };
  {
    ReplayStore store(options());
    std::vector<std::thread> actors;
    for (uint32_t a = 0; a < 4; ++a) {
      actors.emplace_back([&store, a] {
        for (int k = 0; k < 40; ++k) {
          const uint64_t seq = static_cast<uint64_t>(k) * 25;
          const Batch b = MakeBatch(25, static_cast<int>(a), 10000.f * a + seq);
          store.Insert(a, seq, b);
          if (k % 3 == 0) store.Insert(a, seq, b);  // resend
          if (k % 10 == 0) store.Flush();
        }
      });
    }
    std::thread learner([&] {
      Batch out;
      for (int k = 0; k < 300; ++k) store.Sample(TableKind::kOnline, 16, &out);
    });
    for (auto& t : actors) t.join();
    learner.join();
    EXPECT_EQ(store.stats().inserts, 4000u);
    EXPECT_GT(store.stats().wal.segments_created, 10u);
  }
  ReplayStore store(options());
  EXPECT_EQ(store.stats().recovered, 4000u);
  const Batch c = store.Contents(TableKind::kOnline);
  ASSERT_EQ(c.size, 4000);
  for (int a = 0; a < 4; ++a) {
    for (int i = 0; i < 1000; ++i) {  // task a's table: actor a's seqs 0..999 in order
      ASSERT_EQ(c.obs[static_cast<size_t>(a * 1000 + i) * kObsDim], 10000.f * a + i)
          << a << " " << i;
    }
    EXPECT_EQ(store.NextSeq(static_cast<uint32_t>(a)), 1000u);
  }
}

TEST(PersistenceTest, WithoutPersistenceNothingIsWritten) {
  TempDir tmp;
  ReplayStore::Options o = WalOptions("");
  ReplayStore store(o);
  store.Insert(1, 0, MakeBatch(5, 0, 0.f));
  store.Flush();
  EXPECT_FALSE(store.stats().persist);
  EXPECT_TRUE(fs::is_empty(tmp.path()));
}

// The limiter's position (diff = inserts * spi - samples) survives a
// restart: the learner neither gets a burst nor waits, as it would if the
// limiter restarted at the middle of its window.
TEST(PersistenceTest, RateLimiterResumesWhereItStood) {
  TempDir tmp;
  const std::string wal = tmp / "wal";
  auto options = [&] {
    ReplayStore::Options o = WalOptions(wal);
    o.samples_per_insert = 4;
    o.min_size_to_sample = 10;
    o.error_buffer = 200;  // window [-160, 240] around the offset 40
    return o;
  };
  RateLimiter::State before;
  {
    ReplayStore store(options());
    store.Insert(1, 0, MakeBatch(30, 0, 0.f));
    Batch out;
    auto sample = [&] {
      return store.AwaitSample(TableKind::kOnline, 16, std::chrono::milliseconds(0), &out);
    };
    for (int k = 0; k < 5; ++k) ASSERT_EQ(sample(), ReplayStore::SampleStatus::kOk);
    before = store.rate_limiter().state();
    ASSERT_EQ(before.samples, 80);  // diff 30 * 4 - 80 = 40 = the middle: move off it
    for (int k = 0; k < 4; ++k) ASSERT_EQ(sample(), ReplayStore::SampleStatus::kOk);
    before = store.rate_limiter().state();
    ASSERT_EQ(before.samples, 144);  // diff -24
  }                                  // Shutdown saves the state
  ASSERT_TRUE(fs::exists(fs::path(wal) / "limiter.state"));
  {
    ReplayStore store(options());
    const RateLimiter::State after = store.rate_limiter().state();
    EXPECT_EQ(after.inserts, before.inserts);
    EXPECT_EQ(after.samples, before.samples);
  }
  // A narrower window (error_buffer 50: [-10, 90]) with the same ratio
  // would clamp diff -24 to -10; but a state saved under another window is
  // not this run's position at all: the middle of the window.
  {
    ReplayStore::Options o = options();
    o.error_buffer = 50;
    ReplayStore store(o);
    EXPECT_EQ(store.rate_limiter().state().samples, 30 * 4 - 40);
  }
  // Without the file: the middle of the window, as before the state was kept.
  fs::remove(fs::path(wal) / "limiter.state");
  ReplayStore store(options());
  EXPECT_EQ(store.rate_limiter().state().samples, 30 * 4 - 40);
}

// ResumeFrom clamps a saved diff into the window.
TEST(RateLimiterStateTest, SavedDiffIsClampedToTheWindow) {
  const RateLimiter limiter(4, 10, /*min_diff=*/-10, /*max_diff=*/90);
  RateLimiter::Snapshot saved = limiter.snapshot();
  saved.state = {100, 0, 700};  // diff 400 - 700 = -300, below the window
  RateLimiter::State recovered{120, 0, 0};
  EXPECT_EQ(limiter.ResumeFrom(recovered, saved).samples, 480 + 10);  // diff -10
  saved.state = {100, 0, 0};                                          // diff 400, above
  EXPECT_EQ(limiter.ResumeFrom(recovered, saved).samples, 480 - 90);
  EXPECT_EQ(limiter.ResumeFrom(recovered, std::nullopt).samples, 480 - 40);  // the middle
}

TEST(RateLimiterStateTest, FileRoundTripsAndRejectsGarbage) {
  TempDir tmp;
  const std::string path = tmp / "limiter.state";
  const RateLimiter limiter(0.3, 7, 1e-9 - 2.1, 1.7);
  RateLimiter::Snapshot s = limiter.snapshot();
  s.state = {12345678901, 17, 3000000000};
  ASSERT_TRUE(WriteLimiterState(path, s));
  const auto back = ReadLimiterState(path);
  ASSERT_TRUE(back.has_value());
  EXPECT_TRUE(limiter.SameWindow(*back));  // doubles survive the text exactly
  EXPECT_EQ(back->state.inserts, s.state.inserts);
  EXPECT_EQ(back->state.deletes, s.state.deletes);
  EXPECT_EQ(back->state.samples, s.state.samples);
  std::stringstream text;
  text << std::ifstream(path).rdbuf();
  EXPECT_NE(text.str().find("inserts: 12345678901"), std::string::npos) << text.str();
  std::string error;
  for (const char* bad :
       {"", "mtq-rate-limiter-v1 1 2 3\n", "mtq-rate-limiter-v2 1 0 2 5 9 0\n",
        "mtq-rate-limiter-v2 1 0 2 5\n", "inserts: 5\ndeletes: 9\n", "inserts: x\n"}) {
    std::ofstream(path, std::ios::trunc) << bad;
    EXPECT_FALSE(ReadLimiterState(path, &error).has_value()) << bad;
    EXPECT_EQ(error.rfind(path, 0), 0u) << bad << ": " << error;  // names the file
  }
  EXPECT_FALSE(ReadLimiterState(tmp / "missing", &error).has_value());
  EXPECT_EQ(error, "");
  // The plain-text files of earlier builds still load.
  std::ofstream(path, std::ios::trunc) << "mtq-rate-limiter-v2 0.3 -2.1 1.7 120 3 40\n";
  const auto old = ReadLimiterState(path, &error);
  ASSERT_TRUE(old.has_value()) << error;
  EXPECT_DOUBLE_EQ(old->samples_per_insert, 0.3);
  EXPECT_EQ(old->state.inserts, 120);
  EXPECT_EQ(old->state.deletes, 3);
  EXPECT_EQ(old->state.samples, 40);
}

}  // namespace
}  // namespace mtq::replay
