// The real cluster on this host: launcher up -> transitions reach the replay
// server, the learner updates and publishes, actors receive increasing policy
// versions, metrics are written, status reports every role; kill -9 and
// restart of the learner resumes from its checkpoint; down leaves nothing.
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <regex>
#include <thread>

#include <gtest/gtest.h>

#include "tests/common/cluster.h"

namespace mtq::testing {
namespace {

int64_t Pid(const std::string& json, const std::string& role) { return Counter(json, role, "pid"); }

class PipelineTest : public ClusterTest {
 protected:
  void SetUp() override {
    WriteConfig("pipe-test", 3,
                TinyFourRoleCluster("samples_per_insert: 16 error_buffer: 4000", 100));
  }
};

TEST_F(PipelineTest, UpTrainsPublishesResumesAndDownLeavesNothing) {
  const auto t_up = std::chrono::steady_clock::now();
  Up();

  // Transitions reach the replay server, the learner updates, actors get new policies.
  std::string json = WaitFor(
      [](const std::string& j) {
        return Counter(j, "learner", "update_step") >= 150 &&
               Counter(j, "actor", "policy_version") >= 5 &&
               Counter(j, "replay", "online_size") > 0 &&
               Counter(j, "discriminator", "updates") > 0;
      },
      90);
  ASSERT_GE(Counter(json, "learner", "update_step"), 150) << json;
  EXPECT_GT(Counter(json, "replay", "online_size"), 200) << json;
  EXPECT_GE(Counter(json, "actor", "policy_version"), 5) << json;
  EXPECT_GT(Counter(json, "discriminator", "updates"), 0) << json;
  // discriminator.max_updates_per_s holds it back (unpaced, it made ~25 times the learner's
  // updates in the fuzz test).
  const double up_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_up).count();
  EXPECT_LE(Counter(json, "discriminator", "updates"), kDiscriminatorUpdatesPerS * up_s + 10)
      << json;
  for (const char* role : {"replay", "learner", "actor", "discriminator"}) {
    EXPECT_GT(Pid(json, role), 0) << role << " missing in " << json;
  }
  for (const char* f : {"learner-0.jsonl", "actor-0.jsonl", "replay-0.jsonl"}) {
    EXPECT_TRUE(fs::exists(fs::path(run_dir_) / "metrics" / f)) << f;
  }
  EXPECT_TRUE(fs::exists(fs::path(run_dir_) / "logs" / "learner-0.log"));

  // kill -9 the learner, restart it: it resumes from its newest checkpoint and
  // the policy version keeps increasing.
  const int64_t version_before = Counter(json, "learner", "policy_version");
  ASSERT_GT(Pid(json, "learner"), 1) << json;
  ASSERT_EQ(::kill(static_cast<pid_t>(Pid(json, "learner")), SIGKILL), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto [rrc, rout] = Mtq("restart learner");
  ASSERT_EQ(rrc, 0) << rout;
  json = WaitFor(
      [&](const std::string& j) {
        return Counter(j, "learner", "resumed_from") >= 100 &&
               Counter(j, "learner", "policy_version") > version_before;
      },
      60);
  EXPECT_GE(Counter(json, "learner", "resumed_from"), 100) << json;
  EXPECT_GT(Counter(json, "learner", "policy_version"), version_before) << json;
  EXPECT_GE(Counter(json, "learner", "update_step"), Counter(json, "learner", "resumed_from"))
      << json;

  // down stops every process.
  std::vector<pid_t> pids;
  for (const char* role : {"replay", "learner", "actor", "discriminator"}) {
    pids.push_back(static_cast<pid_t>(Pid(json, role)));
  }
  const auto [drc, dout] = Mtq("down");
  EXPECT_EQ(drc, 0) << dout;
  for (pid_t p : pids) EXPECT_NE(::kill(p, 0), 0) << "pid " << p << " still alive";
}

TEST_F(PipelineTest, BadConfigStartsNothing) {
  WriteFile(config_, "run_id: \"x\"\ncluster {\n  process { role: \"pilot\" }\n}\n");
  const auto [rc, out] = Mtq("up " + config_);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("tiny.pbtxt:3:13: cluster.process[0].role"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(fs::path(run_dir_) / "cluster.json"));
}

}  // namespace
}  // namespace mtq::testing
