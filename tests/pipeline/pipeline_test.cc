// The real cluster on this host: launcher up -> transitions reach the replay
// server, the learner updates and publishes, actors receive increasing policy
// versions, metrics are written, status reports every role; kill -9 and
// restart of the learner resumes from its checkpoint; down leaves nothing.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <regex>
#include <thread>

#include "tests/common/subprocess.h"

namespace mtq {
namespace {

namespace fs = std::filesystem;
using testing::RunCapture;

const std::string kRoot = MTQ_REPO_ROOT;

// The integer value of `key` in the status row of `role` (first match), or -1.
int64_t Counter(const std::string& json, const std::string& role, const std::string& key) {
  const size_t at = json.find("\"role\": \"" + role + "\"");
  if (at == std::string::npos) return -1;
  const size_t end = json.find("\"role\":", at + 1);
  const std::string row = json.substr(at, end == std::string::npos ? std::string::npos : end - at);
  std::smatch m;
  if (std::regex_search(row, m, std::regex("\"" + key + "\": (-?[0-9]+)"))) return std::stoll(m[1]);
  return -1;
}

int64_t Pid(const std::string& json, const std::string& role) { return Counter(json, role, "pid"); }

class PipelineTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("mtq_pipe_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    config_ = (dir_ / "tiny.pbtxt").string();
    testing::WriteFile(config_, R"(run_id: "pipe-test"
dds { domain_id: )" + std::to_string(testing::UniqueDomain(3)) +
                                    R"( }
cluster {
  process { role: "replay" }
  process { role: "learner" }
  process { role: "actor" id: 0 }
  process { role: "discriminator" }
}
env { tasks: "reach" }
sac { num_tasks: 8 batch_size: 32 hidden: 32 }
replay { prior_dataset: "deploy/prior/prior.mtqd" min_size_to_sample: 200 samples_per_insert: 16 error_buffer: 4000 flush_interval_ms: 50 }
actor { transitions_per_message: 20 eval_every_episodes: 0 }
learner { publish_every_updates: 10 checkpoint_every_updates: 100 prefetch_batches: 2 }
discriminator { batch_size: 32 min_online: 32 hidden: 16 }
)");
    run_dir_ = (dir_ / "run").string();
    launcher_ = kRoot + "/launch/mtq";
  }
  void TearDown() override {
    RunCapture(launcher_ + " down --run-dir " + run_dir_ + " 2>&1");
    fs::remove_all(dir_);
  }
  std::string Status() {
    return RunCapture(launcher_ + " status --json --wait-ms 5000 --run-dir " + run_dir_).second;
  }
  // Polls status until pred(json) or timeout; returns the last json.
  template <typename Pred>
  std::string WaitFor(Pred pred, int seconds) {
    std::string json;
    for (int i = 0; i < seconds * 2; ++i) {
      json = Status();
      if (pred(json)) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
    return json;
  }
  fs::path dir_;
  std::string config_, run_dir_, launcher_;
};

TEST_F(PipelineTest, UpTrainsPublishesResumesAndDownLeavesNothing) {
  const auto [rc, out] = RunCapture("MTQ_BIN=" + testing::BinDir() + " " + launcher_ + " up " +
                                    config_ + " --run-dir " + run_dir_ + " --detach 2>&1");
  ASSERT_EQ(rc, 0) << out;

  // Transitions reach the replay server, the learner updates, actors get new policies.
  std::string json = WaitFor(
      [](const std::string& j) {
        return Counter(j, "learner", "update_step") >= 150 &&
               Counter(j, "actor", "policy_version") >= 5 && Counter(j, "replay", "online_size") > 0 &&
               Counter(j, "discriminator", "updates") > 0;
      },
      90);
  ASSERT_GE(Counter(json, "learner", "update_step"), 150) << json;
  EXPECT_GT(Counter(json, "replay", "online_size"), 200) << json;
  EXPECT_GE(Counter(json, "actor", "policy_version"), 5) << json;
  EXPECT_GT(Counter(json, "discriminator", "updates"), 0) << json;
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
  ASSERT_EQ(::kill(static_cast<pid_t>(Pid(json, "learner")), SIGKILL), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto [rrc, rout] = RunCapture(launcher_ + " restart learner --run-dir " + run_dir_ + " 2>&1");
  ASSERT_EQ(rrc, 0) << rout;
  json = WaitFor([&](const std::string& j) { return Counter(j, "learner", "resumed_from") >= 100 &&
                                                    Counter(j, "learner", "policy_version") > version_before; },
                 60);
  EXPECT_GE(Counter(json, "learner", "resumed_from"), 100) << json;
  EXPECT_GT(Counter(json, "learner", "policy_version"), version_before) << json;
  EXPECT_GE(Counter(json, "learner", "update_step"), Counter(json, "learner", "resumed_from")) << json;

  // down stops every process.
  std::vector<pid_t> pids;
  for (const char* role : {"replay", "learner", "actor", "discriminator"}) {
    pids.push_back(static_cast<pid_t>(Pid(json, role)));
  }
  const auto [drc, dout] = RunCapture(launcher_ + " down --run-dir " + run_dir_ + " 2>&1");
  EXPECT_EQ(drc, 0) << dout;
  for (pid_t p : pids) EXPECT_NE(::kill(p, 0), 0) << "pid " << p << " still alive";
}

TEST_F(PipelineTest, BadConfigStartsNothing) {
  testing::WriteFile(config_, "run_id: \"x\"\ncluster {\n  process { role: \"pilot\" }\n}\n");
  const auto [rc, out] = RunCapture(launcher_ + " up " + config_ + " --run-dir " + run_dir_ + " 2>&1");
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("tiny.pbtxt:3:13: cluster.process[0].role"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(fs::path(run_dir_) / "cluster.json"));
}

}  // namespace
}  // namespace mtq
