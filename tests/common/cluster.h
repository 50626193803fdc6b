// Shared frame of the cluster tests (pipeline, resilience, fuzz): a tiny
// cluster config in a temp dir, the launcher (up/down/status/restart), and
// status counters by role.
#ifndef MTQ_TESTS_COMMON_CLUSTER_H_
#define MTQ_TESTS_COMMON_CLUSTER_H_

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <regex>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "tests/common/subprocess.h"

namespace mtq::testing {

namespace fs = std::filesystem;

inline const std::string kRoot = MTQ_REPO_ROOT;

// The status row of `role`:`id` in `mtq status --json` output ("" if absent).
inline std::string Row(const std::string& json, const std::string& role, int id = 0) {
  const std::string key = "\"role\": \"" + role + "\", \"id\": " + std::to_string(id) + ",";
  const size_t at = json.find(key);
  if (at == std::string::npos) return "";
  const size_t end = json.find("\"role\":", at + 1);
  return json.substr(at, end == std::string::npos ? std::string::npos : end - at);
}

// The integer value of `key` (first match, so nested "dropped": {...} keys too) or -1.
inline int64_t Counter(const std::string& json, const std::string& role, const std::string& key,
                       int id = 0) {
  const std::string row = Row(json, role, id);
  std::smatch m;
  if (std::regex_search(row, m, std::regex("\"" + key + "\": (-?[0-9]+)"))) return std::stoll(m[1]);
  return -1;
}

// The sum of the integer values inside the object `"key": {...}` of a row.
inline int64_t SumOf(const std::string& json, const std::string& role, const std::string& key,
                     int id = 0) {
  const std::string row = Row(json, role, id);
  std::smatch m;
  if (!std::regex_search(row, m, std::regex("\"" + key + "\": \\{([^}]*)\\}"))) return -1;
  const std::string inner = m[1];
  int64_t sum = 0;
  const std::regex num(": ([0-9]+)");
  for (auto it = std::sregex_iterator(inner.begin(), inner.end(), num);
       it != std::sregex_iterator(); ++it) {
    sum += std::stoll((*it)[1]);
  }
  return sum;
}

// The test cluster's discriminator pace (discriminator.max_updates_per_s).
inline constexpr int kDiscriminatorUpdatesPerS = 200;

// The four-role cluster of the pipeline and fuzz tests: replay (with the
// embedded prior), learner, one reach actor, discriminator, tiny networks.
// `limiter` sets the replay's samples_per_insert and error_buffer.
inline std::string TinyFourRoleCluster(const std::string& limiter, int checkpoint_every_updates) {
  return R"(cluster {
  process { role: "replay" }
  process { role: "learner" }
  process { role: "actor" id: 0 }
  process { role: "discriminator" }
}
env { tasks: "reach" }
sac { num_tasks: 8 batch_size: 32 hidden: 32 }
replay { prior_dataset: "deploy/prior/prior.mtqd" min_size_to_sample: 200 )" +
         limiter + R"( flush_interval_ms: 50 }
actor { transitions_per_message: 20 eval_every_episodes: 0 }
learner { publish_every_updates: 10 checkpoint_every_updates: )" +
         std::to_string(checkpoint_every_updates) + R"( prefetch_batches: 2 }
discriminator { batch_size: 32 min_online: 32 hidden: 16 max_updates_per_s: )" +
         std::to_string(kDiscriminatorUpdatesPerS) + R"( }
)";
}

class ClusterTest : public ::testing::Test {
 protected:
  // `body` is the config after run_id and dds.
  void WriteConfig(const std::string& run_id, int salt, const std::string& body) {
    dir_ = fs::temp_directory_path() /
           ("mtq_res_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    config_ = (dir_ / "tiny.pbtxt").string();
    domain_ = UniqueDomain(salt);
    WriteFile(config_, "run_id: \"" + run_id + "\"\ndds { domain_id: " + std::to_string(domain_) +
                           " }\n" + body);
    run_dir_ = (dir_ / "run").string();
  }
  void TearDown() override {
    if (!run_dir_.empty()) Mtq("down");
    if (!dir_.empty() && !HasFailure()) fs::remove_all(dir_);
  }
  // Runs `launch/mtq <args> --run-dir <run_dir>`; returns (rc, stdout+stderr).
  std::pair<int, std::string> Mtq(const std::string& args) {
    return RunCapture("MTQ_NO_CURRENT_LINK=1 MTQ_BIN=" + BinDir() + " " + kRoot + "/launch/mtq " +
                      args + " --run-dir " + run_dir_ + " 2>&1");
  }
  void Up() {
    const auto [rc, out] = Mtq("up " + config_ + " --detach");
    ASSERT_EQ(rc, 0) << out;
  }
  std::string Status() {
    return RunCapture("MTQ_BIN=" + BinDir() + " " + kRoot +
                      "/launch/mtq status --json --wait-ms 3000 --run-dir " + run_dir_)
        .second;
  }
  // Polls status until pred(json) or the deadline; returns the last json.
  template <typename Pred>
  std::string WaitFor(Pred pred, int seconds) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
    std::string json;
    while (true) {
      json = Status();
      if (pred(json) || std::chrono::steady_clock::now() > until) return json;
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  }
  fs::path dir_;
  std::string config_, run_dir_;
  int domain_ = 0;
};

}  // namespace mtq::testing

#endif  // MTQ_TESTS_COMMON_CLUSTER_H_
