// The cluster tests' status helpers, without a cluster: the failing form of
// a counter (CounterOf, TotalOf) records a failure naming role:id, the key
// and the JSON when the row or the key is missing, and returns the value
// when it is there (the positive control); the lenient form (Counter, SumOf)
// of the WaitFor predicates reads a missing one as -1 without a failure. And
// the unique names of tests/common/subprocess.h.
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include "tests/common/cluster.h"
#include "tools/status_monitor.h"

namespace mtq::testing {
namespace {

// Both status formats: the launcher's `mtq status --json` (Python's spacing)
// and the in-process monitor's (tools::StatusesToJson, compact).
const std::string kLauncherJson =
    R"([{"role": "replay", "id": 0, "state": "ready", "pid": 4242, "counters": )"
    R"({"inserts": 2000, "actors": 2, "dropped": {"wrong_dims": 3, "non_finite": 4}}}, )"
    R"({"role": "actor", "id": 1, "state": "ready", "pid": 4343, "counters": )"
    R"({"env_steps": 77, "policy_version": 5}}])";

std::string MonitorJson() {
  tools::ProcessStatus replay;
  replay.role = "replay";
  replay.state = "ready";
  replay.pid = 4242;
  replay.counters_json = R"({"inserts":2000,"actors":2,"dropped":{"wrong_dims":3,"non_finite":4}})";
  tools::ProcessStatus actor;
  actor.role = "actor";
  actor.id = 1;
  actor.state = "ready";
  actor.pid = 4343;
  actor.counters_json = R"({"env_steps":77,"policy_version":5})";
  return tools::StatusesToJson({replay, actor});
}

TEST(ClusterHelpers, TheFailingFormReturnsTheValueWhenPresent) {
  for (const std::string& json : {kLauncherJson, MonitorJson()}) {
    SCOPED_TRACE(json);
    EXPECT_EQ(CounterOf(json, "replay", "inserts"), 2000);
    EXPECT_EQ(CounterOf(json, "replay", "pid"), 4242);
    EXPECT_EQ(CounterOf(json, "actor", "env_steps", 1), 77);
    EXPECT_EQ(CounterOf(json, "actor", "pid", 1), 4343);
    EXPECT_EQ(TotalOf(json, "replay", "dropped"), 7);
    EXPECT_EQ(CounterOf(json, "replay", "wrong_dims"), 3);  // a nested key, as before
    EXPECT_EQ(FindCounter(json, "actor", "policy_version", 1), 5);
    EXPECT_EQ(FindSum(json, "replay", "dropped"), 7);
  }
}

TEST(ClusterHelpers, TheFailingFormFailsOnAMissingRowNamingRoleIdKeyAndJson) {
  for (const std::string& json : {kLauncherJson, MonitorJson()}) {
    SCOPED_TRACE(json);
    int64_t v = 0;
    // actor:0 is not in the status (actor:1 is).
    EXPECT_NONFATAL_FAILURE(v = CounterOf(json, "actor", "env_steps"),
                            "no status row for actor:0 (reading counter \"env_steps\" of actor:0)");
    EXPECT_EQ(v, kMissingCounter);
    EXPECT_NONFATAL_FAILURE(CounterOf(json, "learner", "update_step"), "status JSON: " + json);
    EXPECT_NONFATAL_FAILURE(v = TotalOf(json, "learner", "dropped"),
                            "no status row for learner:0 (reading counter object \"dropped\"");
    EXPECT_EQ(v, kMissingCounter);
    EXPECT_NONFATAL_FAILURE(CounterOf("", "replay", "inserts"), "status JSON: (empty)");
  }
}

TEST(ClusterHelpers, TheFailingFormFailsOnAMissingKey) {
  for (const std::string& json : {kLauncherJson, MonitorJson()}) {
    SCOPED_TRACE(json);
    EXPECT_NONFATAL_FAILURE(CounterOf(json, "actor", "batches_resent", 1),
                            "the status row of actor:1 has no counter \"batches_resent\"");
    // "inserts" is a number, not an object of counters.
    EXPECT_NONFATAL_FAILURE(TotalOf(json, "replay", "inserts"),
                            "the status row of replay:0 has no counter object \"inserts\"");
    EXPECT_NONFATAL_FAILURE(TotalOf(json, "replay", "store_dropped"), "status JSON: " + json);
  }
}

// The comparisons that passed on a missing row with the lenient form (-1)
// fail with the failing form: a pid that never came back, an actor that is
// gone, a sum of drops with no drop counters.
TEST(ClusterHelpers, ComparisonsThatPassedOnAbsenceNowFail) {
  const std::string gone = MonitorJson();  // no actor:0
  const int64_t old_pid = 4343;
  EXPECT_NE(Counter(gone, "actor", "pid"), old_pid);         // what hosts_test asserted
  EXPECT_LE(Counter(gone, "actor", "env_steps"), 100 + 50);  // and resilience_test
  EXPECT_NONFATAL_FAILURE(EXPECT_NE(CounterOf(gone, "actor", "pid"), old_pid),
                          "no status row for actor:0");
  EXPECT_NONFATAL_FAILURE(EXPECT_LE(CounterOf(gone, "actor", "env_steps"), 100 + 50),
                          "no status row for actor:0");
  // The value itself fails a >=, > or == against a real count.
  EXPECT_NONFATAL_FAILURE(
      {
        const int64_t v = CounterOf(gone, "actor", "policy_version");
        EXPECT_LT(v, 0);
        EXPECT_LT(v + (int64_t{1} << 40), -(int64_t{1} << 60));  // and so do sums with it
      },
      "no status row for actor:0");
  // As a pid_t it is neither 0 (the process group) nor -1 (every process).
  EXPECT_LT(static_cast<pid_t>(kMissingCounter), -1);
  EXPECT_FALSE(ProcessRunning(kMissingCounter));
}

// The failure is reported at the line of the call, not in cluster.h.
TEST(ClusterHelpers, TheFailureIsReportedAtTheCallersLine) {
  ::testing::TestPartResultArray results;
  int line = 0;
  {
    ::testing::ScopedFakeTestPartResultReporter reporter(
        ::testing::ScopedFakeTestPartResultReporter::INTERCEPT_ONLY_CURRENT_THREAD, &results);
    line = __LINE__ + 1;
    CounterOf(kLauncherJson, "learner", "update_step");
  }
  ASSERT_EQ(results.size(), 1);
  const ::testing::TestPartResult& r = results.GetTestPartResult(0);
  EXPECT_TRUE(r.nonfatally_failed());
  EXPECT_NE(std::string(r.file_name()).find("cluster_helpers_test.cc"), std::string::npos)
      << r.file_name();
  EXPECT_EQ(r.line_number(), line);
}

// The lenient form of the WaitFor predicates: absence is "not yet", -1,
// and no failure.
TEST(ClusterHelpers, TheLenientFormReadsAbsenceAsMinusOneWithoutFailing) {
  const std::string json = MonitorJson();
  EXPECT_EQ(Counter(json, "actor", "env_steps"), -1);
  EXPECT_EQ(Counter(json, "actor", "batches_resent", 1), -1);
  EXPECT_EQ(SumOf(json, "learner", "dropped"), -1);
  EXPECT_EQ(FindCounter(json, "actor", "env_steps"), std::nullopt);
  EXPECT_EQ(FindSum(json, "replay", "store_dropped"), std::nullopt);
  EXPECT_EQ(Counter(json, "actor", "env_steps", 1), 77);
  EXPECT_EQ(SumOf(json, "replay", "dropped"), 7);
}

TEST(ClusterHelpers, NamesAreUniquePerCallAndCarryThePidAndTheRunTag) {
  const std::string pid = Base36(static_cast<uint64_t>(::getpid()));
  EXPECT_EQ(RunTag(), RunTag());
  EXPECT_EQ(RunTag().rfind(pid + "-", 0), 0u) << RunTag();
  EXPECT_EQ(RunTag().size(), pid.size() + 1 + 6) << RunTag();
  std::set<std::string> names;
  for (int i = 0; i < 100; ++i) names.insert(UniqueName("mtq-x-"));
  EXPECT_EQ(names.size(), 100u);
  EXPECT_EQ(names.begin()->rfind("mtq-x-" + RunTag() + "-", 0), 0u) << *names.begin();
  std::set<std::string> short_names;
  for (int i = 0; i < 100; ++i) {
    const std::string n = ShortUniqueName("mtq", 12);
    EXPECT_EQ(n.size(), 12u) << n;
    EXPECT_EQ(n.rfind("mtq" + pid, 0), 0u) << n;
    short_names.insert(n);
  }
  EXPECT_GE(short_names.size(), 95u);  // random: 36^4 values, a repeat or two is not impossible
  EXPECT_EQ(Base36(0), "0");
  EXPECT_EQ(Base36(35), "z");
  EXPECT_EQ(Base36(36), "10");
}

}  // namespace
}  // namespace mtq::testing
