// The actor's TransitionPublisher in-process, against an in-memory channel:
// batching and sequence numbers, flow control, resending to a replay server
// that (re)joins, the durable log across a restart, and a stop while no
// replay server is there. The same publisher runs against DDS in the cluster
// tests (tests/resilience).
#include "acting/transition_publisher.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <mutex>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace mtq::acting {
namespace {

namespace fs = std::filesystem;

// A replay server in memory: accepts or refuses writes, counts matches.
class MemoryChannel : public BatchChannel {
 public:
  int replay_servers() const override { return servers.load(); }
  int total_matches() const override { return matches.load(); }
  bool Write(wire::TransitionBatch& w) override {
    std::lock_guard<std::mutex> lock(mu);
    if (servers.load() == 0) return false;  // gone
    if (refuse_next > 0) {
      --refuse_next;
      return false;
    }
    written.push_back(w);
    return true;
  }
  void WaitForAnotherMatch(std::chrono::milliseconds timeout) override {
    std::this_thread::sleep_for(std::min(timeout, std::chrono::milliseconds(5)));
  }
  bool WaitAcknowledged(std::chrono::milliseconds) override { return true; }

  // The first transition seq of every written batch, in order.
  std::vector<uint64_t> FirstSeqs() {
    std::lock_guard<std::mutex> lock(mu);
    std::vector<uint64_t> s;
    for (const auto& w : written) s.push_back(w.first_transition_seq());
    return s;
  }
  void Join() {  // a replay server (re)joins
    servers = 1;
    ++matches;
  }

  std::atomic<int> servers{0}, matches{0};
  std::mutex mu;
  int refuse_next = 0;  // guarded by mu
  std::vector<wire::TransitionBatch> written;
};

struct Harness {
  explicit Harness(const std::string& log_dir = "") {
    PublisherOptions o;
    o.who = {"run-t", "actor", 3};
    o.batch_size = 4;
    o.first_seq = 1000;
    o.log_dir = log_dir;
    publisher = std::make_unique<TransitionPublisher>(
        &channel, o,
        PublisherHooks{[this] { return stop.load(); }, [] { return uint64_t{7}; },
                       [this](const char* s) { states.push_back(s); }, [this] { ++held; }});
  }
  void AddN(int n, int task = 0) {
    std::vector<float> obs(kObsDim, 0.5f), act(kActDim, 0.25f);
    for (int i = 0; i < n; ++i)
      publisher->Add(obs.data(), act.data(), 1.f, obs.data(), false, task);
  }
  MemoryChannel channel;
  std::atomic<bool> stop{false};
  std::vector<std::string> states;
  int held = 0;  // while_held calls
  std::unique_ptr<TransitionPublisher> publisher;
};

std::string TempDir() {
  char tmpl[] = "/tmp/mtq-publisher-XXXXXX";
  return ::mkdtemp(tmpl);
}

TEST(TransitionPublisher, BatchesWithContiguousSequenceNumbers) {
  Harness h;
  h.channel.Join();
  h.AddN(10);  // two full batches of 4, 2 pending
  EXPECT_EQ(h.channel.FirstSeqs(), (std::vector<uint64_t>{1000, 1004}));
  EXPECT_EQ(h.publisher->pending(), 2);
  h.publisher->Publish();
  EXPECT_EQ(h.channel.FirstSeqs(), (std::vector<uint64_t>{1000, 1004, 1008}));
  EXPECT_EQ(h.channel.written[2].count(), 2u);
  EXPECT_EQ(h.channel.written[0].header().run_id(), "run-t");
  EXPECT_EQ(h.channel.written[0].header().policy_version(), 7u);
  EXPECT_EQ(h.publisher->batches_sent(), 3u);
  EXPECT_EQ(h.publisher->transitions_sent(), 10u);
  EXPECT_EQ(h.publisher->resent(), 0u);  // a first match resends nothing
  for (const auto& w : h.channel.written) EXPECT_EQ(w.incarnation_first_seq(), 1000u);
  EXPECT_EQ(h.publisher->incarnation_first_seq(), 1000u);
  EXPECT_EQ(h.publisher->seq_end(), 1010u);
}

TEST(TransitionPublisher, FlowControlWaitsAndNeverDropsABatch) {
  Harness h;
  h.channel.Join();
  h.AddN(4);
  EXPECT_EQ(h.held, 0) << "control: an accepted write lends no time";
  h.channel.refuse_next = 5;  // the server holds inserts back five times
  h.AddN(4);
  EXPECT_EQ(h.publisher->write_waits(), 5u);
  EXPECT_EQ(h.channel.FirstSeqs(), (std::vector<uint64_t>{1000, 1004}));
  EXPECT_EQ(h.held, 5) << "the caller was not given the held writes' time";
}

TEST(TransitionPublisher, AServerThatRejoinsGetsTheRecentBatchesFirst) {
  Harness h;
  h.channel.Join();
  h.AddN(12);        // batches 1000, 1004, 1008
  h.channel.Join();  // restarted: it may have lost them
  h.AddN(4);
  EXPECT_EQ(h.channel.FirstSeqs(),
            (std::vector<uint64_t>{1000, 1004, 1008, 1000, 1004, 1008, 1012}));
  EXPECT_EQ(h.publisher->resent(), 3u);
}

TEST(TransitionPublisher, WithoutAReplayServerItPausesUntilAStopAndKeepsTheBatch) {
  const std::string dir = TempDir();
  {
    Harness h(dir);
    std::thread stopper([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      h.stop = true;
    });
    h.AddN(4);  // no server: blocks in WaitForReplay until the stop
    stopper.join();
    EXPECT_TRUE(h.channel.written.empty());
    EXPECT_EQ(h.publisher->pending(), 4);  // still pending, and logged
    ASSERT_FALSE(h.states.empty());
    EXPECT_EQ(h.states.front(), "waiting");
  }
  // The next start recovers it from the log and resends it at the first match.
  Harness again(dir);
  EXPECT_EQ(again.publisher->log_recovered(), 1u);
  again.channel.Join();
  again.publisher->ResendRecoveredIfMatched();
  EXPECT_EQ(again.channel.FirstSeqs(), (std::vector<uint64_t>{1000}));
  EXPECT_EQ(again.publisher->resent(), 1u);
  fs::remove_all(dir);
}

TEST(TransitionPublisher, LoggedBatchesOfAnEarlierRunGoOutBeforeNewOnes) {
  const std::string dir = TempDir();
  {
    Harness h(dir);
    h.channel.Join();
    h.AddN(8);  // 1000, 1004 written and logged
  }
  Harness again(dir);
  EXPECT_EQ(again.publisher->log_recovered(), 2u);
  again.channel.Join();
  again.AddN(4);  // the recovered two first, then the new one above them
  const auto seqs = again.channel.FirstSeqs();
  ASSERT_EQ(seqs.size(), 3u);
  EXPECT_EQ(seqs[0], 1000u);
  EXPECT_EQ(seqs[1], 1004u);
  EXPECT_GE(seqs[2], 1008u);
  // The logged batches keep their incarnation; this one starts above them.
  EXPECT_EQ(again.channel.written[0].incarnation_first_seq(), 1000u);
  EXPECT_EQ(again.publisher->incarnation_first_seq(), 1008u);
  EXPECT_EQ(again.channel.written[2].incarnation_first_seq(), 1008u);
  EXPECT_EQ(again.publisher->seq_end(), 1012u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace mtq::acting
