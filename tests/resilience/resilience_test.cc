// Kill and resume through the launcher, on loopback with the real binaries:
//  - kill -9 the replay server while an actor publishes, restart it: every
//    transition the actor sent is stored exactly once (WAL + resend of the
//    actor's TRANSIENT_LOCAL history, deduplicated by (actor, seq));
//  - kill -9 an actor under flow control, restart it: its batch log resends
//    what its writer held, so nothing it logged is lost;
//  - a second actor joining mid-run gets the latest policy without a new
//    publication (the policy topic's durability);
//  - launchers on two "hosts" (--host) form one cluster;
//  - every binary refuses a bad config with exit code 2 and file:line: field.
#include <signal.h>

#include <atomic>
#include <fstream>
#include <functional>
#include <future>
#include <regex>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "storage/batch_log.h"
#include "tests/common/cluster.h"

namespace mtq::testing {
namespace {

// Polls `path` (at least once) until `re` has matched `occurrence` times;
// returns that match (empty on timeout). It refers into a copy of the file
// that the next call replaces: read it first.
std::smatch WaitForLogLine(const std::string& path, const std::regex& re, int seconds,
                           size_t occurrence = 1) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  static std::string text;
  do {
    text = ReadFile(path);
    size_t n = 0;
    for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
         ++it) {
      if (++n == occurrence) return *it;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  } while (std::chrono::steady_clock::now() < until);
  return std::smatch();
}

// "[2026-12-13 10:21:48.465]" -> seconds of the day.
double LogTime(const std::string& line_start) {
  std::smatch m;
  if (!std::regex_search(line_start, m, std::regex("(\\d+):(\\d+):(\\d+\\.\\d+)\\]"))) return -1;
  return std::stoi(m[1]) * 3600.0 + std::stoi(m[2]) * 60.0 + std::stod(m[3]);
}

class ResilienceTest : public ClusterTest {};

// The sections after the layout of the churn and two-host tests: a reach
// actor paced by a light limiter, a learner publishing often.
std::string ReachTraining() {
  return TinyReachTraining("samples_per_insert: 16 error_buffer: 4000", 1000);
}

// SIGKILL and wait until the process is gone.
void KillNow(int64_t pid) {
  ASSERT_GT(pid, 1) << "no such process row (kill(-1) would hit every process of the user)";
  ASSERT_EQ(::kill(static_cast<pid_t>(pid), SIGKILL), 0);
  for (int i = 0; i < 500 && ProcessRunning(pid); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_FALSE(ProcessRunning(pid));
}

constexpr int kSteps = 20000;  // the actor's max_env_steps: a known number of transitions

TEST_F(ResilienceTest, ReplayKilledMidRunLosesAndDuplicatesNothing) {
  // A learner consumes, and samples_per_insert paces the actor to it (a
  // free-running actor would finish its steps before the kill lands).
  WriteConfig(
      "res-replay", 11,
      ReplayLearnerActor("samples_per_insert: 32 error_buffer: 4000",
                         "transitions_per_message: 20 max_env_steps: " + std::to_string(kSteps)));
  Up();
  std::string json =
      WaitFor([](const std::string& j) { return Counter(j, "replay", "inserts") >= 2000; }, 30);
  ASSERT_GE(CounterOf(json, "replay", "inserts"), 2000) << json;
  ASSERT_LT(CounterOf(json, "actor", "transitions_sent"), kSteps)
      << "actor finished before the kill: " << json;
  ASSERT_NO_FATAL_FAILURE(KillNow(CounterOf(json, "replay", "pid")));
  const auto [rc, out] = Mtq("restart replay");
  ASSERT_EQ(rc, 0) << out;

  // The actor stops by itself at max_env_steps, after its last batch was
  // written: "done" on mtq/status while it drains.
  json = WaitFor([](const std::string& j) { return InState(j, "actor", "done"); }, 90);
  ASSERT_TRUE(InState(json, "actor", "done"))
      << json << "\nactor log:\n"
      << ReadFile(run_dir_ + "/logs/actor-0.log") << "\nreplay log:\n"
      << ReadFile(run_dir_ + "/logs/replay-0.log");
  // No eval episodes: every step is a sent transition.
  ASSERT_EQ(CounterOf(json, "actor", "transitions_sent"), kSteps) << json;

  json = WaitFor(
      [](const std::string& j) {
        return Counter(j, "replay", "inserts") + Counter(j, "replay", "recovered") >= kSteps;
      },
      30);
  const int64_t inserts = CounterOf(json, "replay", "inserts");
  const int64_t recovered = CounterOf(json, "replay", "recovered");
  EXPECT_GT(recovered, 0) << "nothing came back from the WAL: " << json;
  EXPECT_GT(inserts, 0) << "the actor was done before the kill: " << json;
  // Exact: what the killed server had not yet logged (its reader queue and
  // the WAL's unflushed tail) comes again from the actor, which resends its
  // last 256 batches when a replay server (re)joins; the server keeps only
  // what it lacks, by (actor id, sequence number).
  const int64_t bound = 0;
  EXPECT_LE(inserts + recovered, kSteps) << json;
  EXPECT_GE(inserts + recovered, kSteps - bound) << json;
  std::printf("replay kill: %lld of %d transitions lost (bound %lld)\n",
              static_cast<long long>(kSteps - inserts - recovered), kSteps,
              static_cast<long long>(bound));
  // Never stored twice: the table holds exactly the unique transitions.
  EXPECT_EQ(CounterOf(json, "replay", "online_size"), inserts + recovered)
      << "stored twice: " << json;
  EXPECT_EQ(TotalOf(json, "replay", "dropped"), 0) << json;
  // The ledger agrees: every seq of the actor's incarnation accepted once
  // (the WAL's records and those resent after the kill), none never received.
  EXPECT_EQ(CounterOf(json, "replay", "accepted"), kSteps) << json;
  EXPECT_EQ(CounterOf(json, "replay", "gaps"), 0) << json;
  std::printf(
      "replay kill: recovered %lld from the WAL, %lld inserted after restart, %lld resent "
      "duplicates dropped\n",
      static_cast<long long>(recovered), static_cast<long long>(inserts),
      static_cast<long long>(CounterOf(json, "replay", "duplicates")));
}

// actor.durable_log: kill -9 an actor while flow control holds its batches,
// restart it: the batches its writer held unacknowledged come back from its
// log, so the replay server stores every transition the actor logged, once.
TEST_F(ResilienceTest, ActorKilledMidRunLosesNothingItHadLogged) {
  constexpr int kActorSteps = 4000;  // max_env_steps of the first run
  // And of both runs, for the second: not a multiple of the 500-step
  // episode, so the second run ends mid-episode, and those steps count too.
  constexpr int kTotalSteps = 5750;
  // samples_per_insert 256 at batch 32: 8 updates per transition hold the
  // replay server to a few hundred inserts a second, so the kill finds
  // batches the server has not acknowledged (the actor acting, or done and
  // waiting for them), and the first run stays within the log's 256-batch
  // window (checked below).
  WriteConfig("res-actor", 15,
              ReplayLearnerActor(
                  "samples_per_insert: 256 error_buffer: 13000",
                  "transitions_per_message: 50 max_env_steps: " + std::to_string(kActorSteps)));
  Up();
  std::string json =
      WaitFor([](const std::string& j) { return Counter(j, "replay", "inserts") >= 1000; }, 60);
  ASSERT_GE(CounterOf(json, "replay", "inserts"), 1000) << json;
  // Batches in flight (in the DDS histories, not yet stored): what a kill
  // without the log loses.
  ASSERT_GT(CounterOf(json, "actor", "transitions_sent"), CounterOf(json, "replay", "inserts"))
      << "nothing in flight at the kill: " << json;
  ASSERT_NO_FATAL_FAILURE(KillNow(CounterOf(json, "actor", "pid")));
  const int64_t stored_at_restart = CounterOf(LiveStatus(), "replay", "inserts");
  // The restart is a second leg with a larger budget, as a user extends a
  // run: the first run has often taken all its steps by the kill (its
  // batches wait on flow control), and the second must still have some.
  const std::string run_config = run_dir_ + "/config.pbtxt";
  std::string text = ReadFile(run_config);
  const std::string budget = "max_env_steps: " + std::to_string(kActorSteps);
  ASSERT_NE(text.find(budget), std::string::npos) << text;
  text.replace(text.find(budget), budget.size(), "max_env_steps: " + std::to_string(kTotalSteps));
  ASSERT_TRUE(static_cast<bool>(std::ofstream(run_config) << text)) << run_config;
  auto [rc, out] = Mtq("restart actor:0");
  ASSERT_EQ(rc, 0) << out;

  const std::string log = run_dir_ + "/logs/actor-0.log";
  const auto rec = WaitForLogLine(
      log, std::regex("actor log: (\\d+) batches \\((\\d+) transitions\\) of an earlier run"), 20);
  ASSERT_FALSE(rec.empty()) << ReadFile(log);
  const int64_t logged_batches = std::stoll(rec[1]), logged = std::stoll(rec[2]);
  ASSERT_LT(logged_batches, 256)
      << "the first run outgrew the log window; the count below would be partial";
  // The restarted actor went on counting episodes (the expert-mixing schedule
  // and the reset seeds with them) and env steps (max_env_steps with them).
  const auto counters = WaitForLogLine(
      log,
      std::regex("episode counters of an earlier run: reach at episode (\\d+), (\\d+) env steps"),
      20);
  ASSERT_FALSE(counters.empty()) << ReadFile(log);
  const int64_t episodes_before = std::stoll(counters[1]), steps_before = std::stoll(counters[2]);
  // The first run had taken the 1,000 steps stored before the kill: two
  // finished 500-step episodes at least, and only finished ones count.
  EXPECT_GE(episodes_before, 2);
  EXPECT_GE(steps_before, 1000);
  EXPECT_EQ(steps_before % 500, 0);
  const std::regex stop_re("stopping after (\\d+) env steps \\((\\d+) transitions sent\\)");
  const auto done = WaitForLogLine(log, stop_re, 90);
  ASSERT_FALSE(done.empty()) << ReadFile(log);
  // max_env_steps counts both runs: the second takes only what was left.
  EXPECT_EQ(std::stoll(done[1]), kTotalSteps);
  const int64_t second_run_sent = std::stoll(done[2]);
  ASSERT_EQ(second_run_sent, kTotalSteps - steps_before);
  const std::string rows = ReadFile(run_dir_ + "/metrics/actor-0.jsonl");
  const std::regex episode_re("\"episode\":(\\d+)");
  int64_t last = -1, n_rows = 0;
  for (auto it = std::sregex_iterator(rows.begin(), rows.end(), episode_re);
       it != std::sregex_iterator(); ++it, ++n_rows) {
    const int64_t episode = std::stoll((*it)[1]);
    EXPECT_GT(episode, last) << "episode index repeated or went back after the restart";
    last = episode;
  }
  // Both runs' finished episodes, indices 1..11 (a kill between saving the
  // counters and writing the row may leave one gap).
  EXPECT_EQ(last, kTotalSteps / 500) << rows;
  EXPECT_GE(n_rows, kTotalSteps / 500 - 1) << rows;

  json = WaitFor(
      [&](const std::string& j) {
        return Counter(j, "replay", "inserts") >= logged + second_run_sent;
      },
      60);
  const int64_t inserts = CounterOf(json, "replay", "inserts");
  // Exact: everything the first run logged (received before the kill or
  // resent from the log after it) and the second run's steps, nothing twice.
  EXPECT_EQ(inserts, logged + second_run_sent) << json;
  EXPECT_EQ(CounterOf(json, "replay", "online_size"), inserts) << json;
  EXPECT_EQ(CounterOf(json, "replay", "recovered"), 0) << json;
  EXPECT_EQ(TotalOf(json, "replay", "dropped"), 0) << json;
  std::printf(
      "actor kill: the first run logged %lld transitions, %lld stored at the restart; "
      "the second took the %lld steps left of %d; %lld resent duplicates dropped; 0 lost\n",
      static_cast<long long>(logged), static_cast<long long>(stored_at_restart),
      static_cast<long long>(second_run_sent), kTotalSteps,
      static_cast<long long>(CounterOf(json, "replay", "duplicates")));

  // A third leg with the budget unchanged has nothing left: it takes no
  // step, and resends its log at start (duplicates, which the server drops)
  // though it has no new batch to send them with.
  const int64_t duplicates = CounterOf(json, "replay", "duplicates");
  std::tie(rc, out) = Mtq("restart actor:0");
  ASSERT_EQ(rc, 0) << out;
  const auto last_stop = WaitForLogLine(log, stop_re, 60, /*occurrence=*/2);
  ASSERT_FALSE(last_stop.empty()) << ReadFile(log);
  const std::string last_steps = last_stop[1], last_sent = last_stop[2];  // before the next read
  EXPECT_TRUE(WaitForLogLine(log, stop_re, 0, /*occurrence=*/3).empty()) << ReadFile(log);
  EXPECT_EQ(last_steps, std::to_string(kTotalSteps)) << ReadFile(log);
  EXPECT_EQ(last_sent, "0") << ReadFile(log);
  json = WaitFor(
      [&](const std::string& j) { return Counter(j, "replay", "duplicates") > duplicates; }, 30);
  EXPECT_GT(CounterOf(json, "replay", "duplicates"), duplicates) << "the third leg resent nothing";
  EXPECT_EQ(CounterOf(json, "replay", "inserts"), inserts) << json;
}

// The learner publishes once, at its start, and never again while it trains:
// an actor that joins later can only have a policy if the policy topic's
// durability hands it the latest sample at once. No clock is read, so load
// cannot fail it; the latency is printed for docs/performance.md.
// SIGTERM (`mtq down`) while flow control holds an actor's write: the write
// returns on the stop with its batch still pending. The actor's other envs
// must not step on (they appended past the full batch, out of bounds), and
// the pending batch, logged once before the write, must not be logged again
// by the final publish. Three envs, no learner: the replay server holds the
// actor once min_size_to_sample + error_buffer / samples_per_insert are in.
TEST_F(ResilienceTest, ActorStoppedWhileFlowControlHoldsItLogsEachBatchOnceAndWhole) {
  constexpr int kPerMessage = 20;
  WriteConfig("res-stop", 16,
              R"(cluster {
  process { role: "replay" }
  process { role: "actor" id: 0 }
}
env { tasks: "reach" tasks: "drawer-close" tasks: "window-close" }
sac { num_tasks: 8 batch_size: 32 hidden: 32 }
replay { min_size_to_sample: 200 samples_per_insert: 16 error_buffer: 400 flush_interval_ms: 50 }
actor { eval_every_episodes: 0 transitions_per_message: )" +
                  std::to_string(kPerMessage) + " }\n");
  Up();
  std::string json =
      WaitFor([](const std::string& j) { return Counter(j, "actor", "write_waits") >= 3; }, 60);
  ASSERT_GE(CounterOf(json, "actor", "write_waits"), 3) << "the actor was never held: " << json;
  const int64_t pid = CounterOf(json, "actor", "pid");
  ASSERT_GT(pid, 1) << json;
  ASSERT_EQ(::kill(static_cast<pid_t>(pid), SIGTERM), 0);
  for (int i = 0; i < 3000 && ProcessRunning(pid); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_FALSE(ProcessRunning(pid)) << "the actor did not stop within 30 s";
  const std::string log = ReadFile(run_dir_ + "/logs/actor-0.log");
  EXPECT_NE(log.find("stopping after"), std::string::npos) << "no clean stop: " << log;

  storage::BatchLog batch_log(run_dir_ + "/actor_log/actor-0", 1 << 20);
  const std::vector<wire::TransitionBatch> logged = batch_log.Recover();
  ASSERT_FALSE(logged.empty());
  uint64_t next_seq = 0;
  for (const auto& b : logged) {
    EXPECT_GE(b.count(), 1u);
    EXPECT_LE(b.count(), static_cast<uint32_t>(kPerMessage)) << "a batch past its buffer";
    EXPECT_GE(b.first_transition_seq(), next_seq) << "a batch logged twice, or out of order";
    next_seq = b.first_transition_seq() + b.count();
  }
  std::printf("actor stopped under flow control: %zu batches logged, the last ending at seq %llu\n",
              logged.size(), static_cast<unsigned long long>(next_seq));
}

// A best-effort monitor of mtq/transitions (mtq-topic hz) is no replay
// server: while the only replay server is gone, the actor pauses as it does
// without the monitor, instead of acting on for the monitor alone (its
// batches pushed out of the 256-batch resend window, lost at the rejoin).
TEST_F(ResilienceTest, AMonitorDoesNotKeepTheActorActingWithoutAReplayServer) {
  WriteConfig("res-monitor", 18, R"(cluster {
  process { role: "replay" }
  process { role: "actor" id: 0 }
}
env { tasks: "reach" }
sac { num_tasks: 8 batch_size: 32 hidden: 32 }
replay { min_size_to_sample: 200 samples_per_insert: 16 error_buffer: 400 flush_interval_ms: 50 }
actor { transitions_per_message: 20 eval_every_episodes: 0 }
)");
  // No learner: flow control holds the actor once 225 transitions are in (a
  // free-running actor, 12,000 steps/s with its log and the WAL, starved the
  // disk of the tests beside it). Held, its write is what the monitor would
  // let through once the replay server is gone.
  Up();
  std::string json =
      WaitFor([](const std::string& j) { return Counter(j, "actor", "write_waits") >= 2; }, 60);
  ASSERT_GE(CounterOf(json, "actor", "write_waits"), 2) << json;
  config::DdsConfig dcfg;
  dcfg.set_domain_id(static_cast<uint32_t>(domain_));
  dcfg.set_profiles_file(kRoot + "/deploy/dds_profiles.xml");
  dcfg.set_participant_profile("mtq_participant_udp");  // see LiveStatus
  dds::Participant p(dcfg);
  dds::Reader<wire::TransitionBatchPubSubType> monitor(
      p, dds::kTransitionsTopic, "monitor_reader",
      [](wire::TransitionBatch&, const dds::fdds::SampleInfo&) {});
  ASSERT_TRUE(monitor.WaitForMatch(1, std::chrono::seconds(10)));

  ASSERT_NO_FATAL_FAILURE(KillNow(CounterOf(json, "replay", "pid")));
  const auto waiting = [](const std::string& j) { return InState(j, "actor", "waiting"); };
  json = WaitFor(waiting, 30);
  EXPECT_TRUE(waiting(json)) << "the actor acts on for the monitor alone: " << json;
  // Paused: its step count stands still while the server is gone.
  const int64_t steps = CounterOf(json, "actor", "env_steps");
  std::this_thread::sleep_for(std::chrono::seconds(2));
  EXPECT_LE(CounterOf(LiveStatus(), "actor", "env_steps"), steps + 50);

  auto [rc, out] = Mtq("restart replay");
  ASSERT_EQ(rc, 0) << out;
  // Resumed: it resends its recent batches to the new server (and is held
  // by flow control again).
  json = WaitFor(
      [&](const std::string& j) {
        return !waiting(j) && Counter(j, "actor", "batches_resent") > 0;
      },
      60);
  EXPECT_FALSE(waiting(json)) << "the actor did not resume: " << json;
  EXPECT_GT(CounterOf(json, "actor", "batches_resent"), 0) << json;
}

TEST_F(ResilienceTest, SecondActorGetsTheCurrentPolicyAtOnce) {
  std::string training = ReachTraining();
  const std::string every = "publish_every_updates: 10 ";
  training.replace(training.find(every), every.size(), "publish_every_updates: 1000000 ");
  WriteConfig("res-churn", 12, R"(cluster {
  process { role: "replay" }
  process { role: "learner" }
  process { role: "actor" id: 0 }
})" + training);
  Up();
  std::string json =
      WaitFor([](const std::string& j) { return Counter(j, "learner", "update_step") >= 100; }, 60);
  ASSERT_GE(CounterOf(json, "learner", "update_step"), 100) << json;
  const int64_t version = CounterOf(json, "learner", "policy_version");
  ASSERT_GE(version, 1) << json;

  // Actor 1 is not in the layout: started by hand, as on another host.
  const std::string log = run_dir_ + "/logs/actor-1.log";
  Subprocess actor({BinDir() + "/mtq-actor", "--config", run_dir_ + "/config.pbtxt", "--run-dir",
                    run_dir_, "--id", "1", "--log-level", "info"},
                   run_dir_ + "/logs/actor-1.out");
  const auto m = WaitForLogLine(
      log,
      std::regex(
          "\\[([^\\]]+)\\] \\[info\\] \\[actor:1[^\\]]*\\] starting[^\\n]*\\n(?:[^\\n]*\\n)*?"
          "\\[([^\\]]+)\\] [^\\n]*first policy received: version (\\d+)"),
      30);
  ASSERT_FALSE(m.empty()) << "no policy reached the late actor: " << ReadFile(log);
  EXPECT_EQ(std::stoll(m[3]), version) << "not the learner's one published policy";
  EXPECT_EQ(CounterOf(LiveStatus(), "learner", "policy_version"), version)
      << "the learner published again: the test no longer isolates durability";
  const double latency = LogTime(m[2].str() + "]") - LogTime(m[1].str() + "]");
  std::printf("second actor: policy version %s %.3f s after its start\n", m[3].str().c_str(),
              latency);

  // The cluster carries on with it, and after it leaves.
  const int64_t steps = CounterOf(LiveStatus(), "learner", "update_step");
  json = WaitFor(
      [&](const std::string& j) {
        return Counter(j, "learner", "update_step") > steps + 50 &&
               Counter(j, "replay", "actors") >= 2;
      },
      30);
  EXPECT_GE(CounterOf(json, "replay", "actors"), 2) << json;
  actor.Signal(SIGTERM);
  EXPECT_EQ(actor.Wait(std::chrono::seconds(15)), 0);
  const int64_t steps2 = CounterOf(LiveStatus(), "learner", "update_step");
  json = WaitFor(
      [&](const std::string& j) { return Counter(j, "learner", "update_step") > steps2 + 50; }, 30);
  EXPECT_GT(CounterOf(json, "learner", "update_step"), steps2 + 50) << json;
  for (const char* role : {"replay", "learner", "actor"})
    EXPECT_TRUE(ProcessRunning(CounterOf(json, role, "pid"))) << role;
}

// Two launchers with --host, as on two machines (here one machine, two run
// folders): "hub" runs replay and learner, "edge" the actors. DDS discovery
// joins them into one cluster; each launcher owns only its host's processes.
// A learner restarted on a run that has reached max_updates (the next leg of
// a demo, a protocol rerun) is done at once: it did one more update and
// saved ckpt-(max + 1) at every restart.
TEST_F(ResilienceTest, LearnerRestartedAfterMaxUpdatesStaysAtIt) {
  constexpr int kMaxUpdates = 300;
  WriteConfig("res-max", 17,
              R"(cluster {
  process { role: "replay" }
  process { role: "learner" }
  process { role: "actor" id: 0 }
}
env { tasks: "reach" }
sac { num_tasks: 8 batch_size: 32 hidden: 32 }
replay { min_size_to_sample: 200 flush_interval_ms: 50 }
actor { transitions_per_message: 20 eval_every_episodes: 0 }
learner { publish_every_updates: 50 checkpoint_every_updates: 100 prefetch_batches: 2 max_updates: )" +
                  std::to_string(kMaxUpdates) + " }\n");
  Up();
  const auto done = [](const std::string& j) { return InState(j, "learner", "done"); };
  std::string json = WaitFor(done, 60);
  ASSERT_TRUE(done(json)) << json;
  EXPECT_EQ(CounterOf(json, "learner", "update_step"), kMaxUpdates) << json;
  auto [rc, out] = Mtq("restart learner");
  ASSERT_EQ(rc, 0) << out;
  // The new process resumed at 300 and is done at once, without an update.
  const auto resumed_done = [&](const std::string& j) {
    return done(j) && Counter(j, "learner", "resumed_from") == kMaxUpdates;
  };
  json = WaitFor(resumed_done, 30);
  ASSERT_TRUE(resumed_done(json)) << json << "\n" << ReadFile(run_dir_ + "/logs/learner-0.log");
  EXPECT_EQ(CounterOf(json, "learner", "update_step"), kMaxUpdates) << json;
  std::tie(rc, out) = Mtq("down");
  ASSERT_EQ(rc, 0) << out;
  const std::string newest = "ckpt-" + std::string(9, '0') + std::to_string(kMaxUpdates) + ".bin";
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(run_dir_ + "/checkpoints"))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  ASSERT_FALSE(names.empty());
  EXPECT_EQ(names.back(), newest) << "a checkpoint past max_updates";
}

TEST_F(ResilienceTest, LaunchersOnTwoHostsFormOneCluster) {
  WriteConfig("res-hosts", 13, R"(cluster {
  process { role: "replay" host: "hub" }
  process { role: "learner" host: "hub" }
  process { role: "actor" id: 0 host: "edge" }
  process { role: "actor" id: 1 host: "edge" }
})" + ReachTraining(),
              // Hosts other than localhost: a mode that reaches them, opted into.
              "insecure_network: true discovery { mode: MULTICAST }");
  auto [rc, out] = Mtq("up " + config_ + " --detach --host nowhere");
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("no process has host \"nowhere\" (hosts: edge, hub)"), std::string::npos)
      << out;
  EXPECT_FALSE(fs::exists(fs::path(run_dir_) / "cluster.json"));

  std::tie(rc, out) = Mtq("up " + config_ + " --detach --host hub");
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("all 2 processes ready"), std::string::npos) << out;
  const std::string edge_dir = (dir_ / "edge").string();
  const std::string edge = "MTQ_NO_CURRENT_LINK=1 MTQ_BIN=" + BinDir() + " " + kRoot +
                           "/launch/mtq %s --run-dir " + edge_dir + " 2>&1";
  auto on_edge = [&](const std::string& args) {
    char cmd[2048];
    std::snprintf(cmd, sizeof(cmd), edge.c_str(), args.c_str());
    return RunCapture(cmd);
  };
  struct DownEdge {
    std::function<void()> f;
    ~DownEdge() { f(); }
  } down_edge{[&] { on_edge("down"); }};
  std::tie(rc, out) = on_edge("up " + config_ + " --detach --host edge");
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("all 2 processes ready"), std::string::npos) << out;

  // The hub's replay stores both edge actors' transitions and its learner
  // trains on them. Read through the hub's launcher: what it lists is tested.
  const std::string json = WaitFor(
      [](const std::string& j) {
        return Counter(j, "replay", "actors") >= 2 && Counter(j, "learner", "update_step") >= 50;
      },
      60, [this] { return Status(); });
  EXPECT_GE(CounterOf(json, "replay", "actors"), 2) << json;
  EXPECT_GE(CounterOf(json, "learner", "update_step"), 50) << json;
  // Every host's processes, read over DDS: the edge's actors too, alive.
  EXPECT_NE(Row(json, "actor", 0), "") << "the hub launcher misses the edge's actors: " << json;
  // The edge's status lists its actors, which act on the hub learner's policy.
  const std::string edge_json = on_edge("status --json --wait-ms 3000").second;
  for (int id : {0, 1}) {
    EXPECT_GT(CounterOf(edge_json, "actor", "transitions_sent", id), 0) << edge_json;
    EXPECT_GE(CounterOf(edge_json, "actor", "policy_version", id), 2) << edge_json;
  }
  EXPECT_NE(Row(edge_json, "replay"), "") << "the edge misses the hub's replay: " << edge_json;
  std::tie(rc, out) = on_edge("down");
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("stopped 2 processes"), std::string::npos) << out;
}

// ---- config errors: every binary, exit 2, file:line: field, nothing started ----

struct BadConfig {
  const char* name;
  std::string text;
  std::string expect;  // substring of the message (after the file name)
  std::string valid;   // the same config with the bad part fixed: the control
};

class ConfigErrorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("mtq_res_cfg_" + RunTag());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // Runs `binary --config path` for up to `seconds`; returns (rc, output).
  std::pair<int, std::string> Run(const std::string& binary, const std::string& path,
                                  int seconds = 20) {
    return RunCapture("timeout -k 10 " + std::to_string(seconds) + " " + BinDir() + "/" + binary +
                      " --config " + path + " --run-dir " + (dir_ / "run").string() +
                      " --id 0 2>&1");
  }
  // The control of a refusal: each binary, on `text` written to `name`, is
  // still running when a timeout of `seconds` stops it, and logged `marker`
  // (a line it writes only past the check the refusal is made in). The
  // binaries run at once, so that the controls cost `seconds` in all.
  void ExpectAccepted(const std::vector<std::string>& binaries, const std::string& name,
                      const std::string& text, const std::vector<std::string>& markers,
                      int seconds) {
    const std::string path = (dir_ / name).string();
    WriteFile(path, text);
    std::vector<std::future<std::pair<int, std::string>>> runs;
    for (const std::string& bin : binaries) {
      runs.push_back(std::async(std::launch::async, [=] { return Run(bin, path, seconds); }));
    }
    for (size_t i = 0; i < binaries.size(); ++i) {
      const auto [rc, out] = runs[i].get();
      // timeout's 124 (stopped by SIGTERM) or 137 (by the SIGKILL after it).
      EXPECT_TRUE(rc == 124 || rc == 137)
          << binaries[i] << " " << name << " exited " << rc << " before the timeout: " << out;
      EXPECT_NE(out.find(markers[i]), std::string::npos)
          << binaries[i] << " " << name << ": " << out;
      EXPECT_EQ(out.find("config error"), std::string::npos) << binaries[i] << ": " << out;
    }
  }
  fs::path dir_;
};

const std::vector<std::string> kBinaries = {"mtq-actor", "mtq-replay", "mtq-learner",
                                            "mtq-discriminator"};
// Each process logs this right after its config has loaded and validated.
constexpr const char* kStarting = "starting (config ";
constexpr int kControlSeconds = 4;
// Enough for an actor to find the replay server on a loaded machine.
constexpr int kActingSeconds = 15;

TEST_F(ConfigErrorTest, EveryBinaryRejectsBadFieldsRangesAndMissingFiles) {
  const std::string dds = "dds { domain_id: " + std::to_string(UniqueDomain(13)) + " }\n";
  const std::vector<BadConfig> cases = {
      {"unknown_field.pbtxt",
       "run_id: \"x\"\n" + dds + "learner {\n  publish_every_updates: 10\n  bogus_field: 3\n}\n",
       "unknown_field.pbtxt:5:",
       "run_id: \"x\"\n" + dds + "learner {\n  publish_every_updates: 10\n}\n"},
      {"out_of_range.pbtxt", "run_id: \"x\"\n" + dds + "sac {\n  tau: 0.01\n  gamma: 1.5\n}\n",
       "out_of_range.pbtxt:5:3: sac.gamma",
       "run_id: \"x\"\n" + dds + "sac {\n  tau: 0.01\n  gamma: 0.99\n}\n"},
      {"bad_range_replay.pbtxt", "run_id: \"x\"\n" + dds + "replay {\n  flush_interval_ms: 0\n}\n",
       "bad_range_replay.pbtxt:4:3: replay.flush_interval_ms",
       "run_id: \"x\"\n" + dds + "replay {\n  flush_interval_ms: 100\n}\n"},
  };
  for (const BadConfig& c : cases) {
    const std::string path = (dir_ / c.name).string();
    WriteFile(path, c.text);
    for (const std::string& bin : kBinaries) {
      const auto [rc, out] = Run(bin, path);
      EXPECT_EQ(rc, 2) << bin << " " << c.name << ": " << out;
      EXPECT_NE(out.find(c.expect), std::string::npos) << bin << " " << c.name << ": " << out;
      if (std::string(c.name) == "unknown_field.pbtxt") {
        EXPECT_NE(out.find("bogus_field"), std::string::npos) << bin << ": " << out;
      }
      EXPECT_EQ(out.find("ready"), std::string::npos) << bin << ": " << out;
      EXPECT_EQ(out.find(kStarting), std::string::npos) << bin << ": " << out;
    }
    ExpectAccepted(kBinaries, std::string("valid_") + c.name, c.valid,
                   std::vector<std::string>(kBinaries.size(), kStarting), kControlSeconds);
  }
  for (const std::string& bin : kBinaries) {
    const auto [rc, out] = Run(bin, (dir_ / "no_such.pbtxt").string());
    EXPECT_EQ(rc, 2) << bin << ": " << out;
    EXPECT_NE(out.find("no_such.pbtxt"), std::string::npos) << bin << ": " << out;
  }
}

TEST_F(ConfigErrorTest, ActorRejectsUnknownTaskAndReplayAMissingPrior) {
  const std::string dds = "dds { domain_id: " + std::to_string(UniqueDomain(14)) + " }\n";
  const std::string task = (dir_ / "task.pbtxt").string();
  WriteFile(task, "run_id: \"x\"\n" + dds +
                      "sac { num_tasks: 8 }\nenv {\n  tasks: \"reach\"\n  tasks: \"juggle\"\n}\n");
  auto [rc, out] = Run("mtq-actor", task);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_TRUE(std::regex_search(out, std::regex("task\\.pbtxt:[0-9]+:[0-9]+: env\\.tasks"))) << out;
  EXPECT_NE(out.find("juggle"), std::string::npos) << out;
  EXPECT_EQ(out.find("acting on"), std::string::npos) << out;

  const std::string prior = (dir_ / "prior.pbtxt").string();
  WriteFile(prior, "run_id: \"x\"\n" + dds +
                       "replay {\n  prior_dataset: \"/nonexistent/prior.mtqd\"\n}\n");
  std::tie(rc, out) = Run("mtq-replay", prior);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("prior.pbtxt:4:3: replay.prior_dataset"), std::string::npos) << out;
  EXPECT_NE(out.find("/nonexistent/prior.mtqd"), std::string::npos) << out;
  EXPECT_EQ(out.find("replay store ready"), std::string::npos) << out;

  // The control, both at once: the actor acts on known tasks once the
  // replay server, without a prior, has opened its store.
  ExpectAccepted({"mtq-actor", "mtq-replay"}, "valid.pbtxt",
                 "run_id: \"x\"\n" + dds +
                     "sac { num_tasks: 8 }\nenv {\n  tasks: \"reach\"\n  tasks: \"push\"\n}\n",
                 {"acting on 2 tasks", "replay store ready"}, kActingSeconds);
}

TEST_F(ConfigErrorTest, LauncherStartsNothingOnABadConfigOrAnUnknownRole) {
  const std::string launcher =
      "MTQ_NO_CURRENT_LINK=1 MTQ_BIN=" + BinDir() + " " + kRoot + "/launch/mtq ";
  const std::string run = (dir_ / "run").string();
  const std::string path = (dir_ / "cluster.pbtxt").string();
  WriteFile(path,
            "run_id: \"x\"\ncluster {\n  process { role: \"replay\" }\n  process { role: \"actor\" "
            "bogus: 1 }\n}\n");
  auto [rc, out] = RunCapture(launcher + "up " + path + " --run-dir " + run + " 2>&1");
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("cluster.pbtxt:4:"), std::string::npos) << out;
  EXPECT_NE(out.find("bogus"), std::string::npos) << out;
  EXPECT_NE(out.find("nothing was started"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(fs::path(run) / "cluster.json"));
  WriteFile(path,
            "run_id: \"x\"\ncluster {\n  process { role: \"replay\" }\n  process { role: "
            "\"critic\" id: 1 }\n}\n");
  std::tie(rc, out) = RunCapture(launcher + "up " + path + " --run-dir " + run + " 2>&1");
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("cluster.pbtxt:4:"), std::string::npos) << out;
  EXPECT_NE(out.find("cluster.process[1].role"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(fs::path(run) / "cluster.json"));

  // The control: the same cluster with a known role starts, and stops again.
  WriteFile(path, "run_id: \"x\"\ndds { domain_id: " + std::to_string(UniqueDomain(15)) +
                      " }\ncluster {\n  process { role: \"replay\" }\n  process { role: "
                      "\"actor\" id: 1 }\n}\n");
  std::tie(rc, out) = RunCapture(launcher + "up " + path + " --detach --run-dir " + run + " 2>&1");
  EXPECT_EQ(rc, 0) << out;
  EXPECT_TRUE(fs::exists(fs::path(run) / "cluster.json")) << out;
  std::tie(rc, out) = RunCapture(launcher + "down --run-dir " + run + " 2>&1");
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("stopped 2 processes"), std::string::npos) << out;
}

// export_prior arrives from the network: it may name a file of the run's
// exports folder (data/*.mtqd) only. Sent on the wire by the real
// mtq-control: an absolute path beside the run folder, a '..' path and a path
// through a symbolic link in the run folder that points outside are refused
// as outside; cluster.json and a file in the WAL's folder as no export's
// place; the same command for data/inside.mtqd (the control) writes its file.
TEST_F(ResilienceTest, ExportPriorFromTheWireWritesOnlyInsideTheRunFolder) {
  WriteConfig("mtq-export", 31,
              "cluster {\n  process { role: \"replay\" }\n}\n" +
                  TinyReachTraining("samples_per_insert: 0", 100000));
  Up();
  std::string json =
      WaitFor([](const std::string& j) { return InState(j, "replay", "ready"); }, 30);
  ASSERT_TRUE(InState(json, "replay", "ready")) << json;
  const fs::path outside = dir_ / "outside";
  fs::create_directories(outside);
  fs::create_directory_symlink(outside, fs::path(run_dir_) / "link");
  const auto send = [&](const std::string& path) {
    const auto [rc, out] = RunCapture(BinDir() + "/mtq-control --config " + config_ +
                                      " --run-dir " + (dir_ / "ctl").string() +
                                      " --log-level warn --target replay --command export_prior"
                                      " --args '" +
                                      path + "' --readers 1 --wait-ms 20000 2>&1");
    EXPECT_EQ(rc, 0) << path << ": " << out;
  };
  send((outside / "absolute.mtqd").string());
  send("../outside/up.mtqd");
  send("link/through-link.mtqd");
  // Inside the run folder but no export's place: the run's own files.
  const std::string cluster_json = ReadFile(run_dir_ + "/cluster.json");
  ASSERT_FALSE(cluster_json.empty());
  send("cluster.json");
  send("replay_wal/stranger.mtqd");
  const fs::path inside = fs::path(run_dir_) / "data" / "inside.mtqd";
  send("data/inside.mtqd");
  for (int i = 0; i < 400 && !fs::exists(inside); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_TRUE(fs::exists(inside)) << "the control: an export inside the run folder";
  EXPECT_TRUE(fs::is_empty(outside)) << "a file was written outside the run folder";
  EXPECT_EQ(ReadFile(run_dir_ + "/cluster.json"), cluster_json);
  EXPECT_FALSE(fs::exists(fs::path(run_dir_) / "replay_wal" / "stranger.mtqd"));
  json = WaitFor(
      [](const std::string& j) {
        return Counter(j, "replay", "path_outside_run") >= 3 &&
               Counter(j, "replay", "export_refused") >= 2;
      },
      10);
  EXPECT_EQ(CounterOf(json, "replay", "path_outside_run"), 3) << json;
  EXPECT_EQ(CounterOf(json, "replay", "export_refused"), 2) << json;
  EXPECT_NE(ReadFile(run_dir_ + "/logs/replay-0.log").find("refused: '..' in the path"),
            std::string::npos);
}

}  // namespace
}  // namespace mtq::testing
