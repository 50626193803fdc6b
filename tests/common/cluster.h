// Shared frame of the cluster tests (pipeline, resilience, fuzz): a tiny
// cluster config in a temp dir, the launcher (up/down/status/restart), a
// live in-process status monitor, and status counters by role.
#ifndef MTQ_TESTS_COMMON_CLUSTER_H_
#define MTQ_TESTS_COMMON_CLUSTER_H_

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/dds.h"
#include "tests/common/subprocess.h"
#include "tools/status_monitor.h"

namespace mtq::testing {

namespace fs = std::filesystem;

inline const std::string kRoot = MTQ_REPO_ROOT;

// The status row of `role`:`id` in a status JSON array ("" if absent): the
// launcher's `mtq status --json` (Python's ", " / ": " spacing) or
// ClusterTest::LiveStatus (compact); both put "role" then "id" first.
inline std::string Row(const std::string& json, const std::string& role, int id = 0) {
  std::smatch m;
  if (!std::regex_search(json, m,
                         std::regex("\"role\":\\s*\"" + role + "\",\\s*\"id\":\\s*" +
                                    std::to_string(id) + "\\s*,"))) {
    return "";
  }
  const size_t at = m.position(0);
  const size_t end = json.find("\"role\":", at + 1);
  return json.substr(at, end == std::string::npos ? std::string::npos : end - at);
}

// True if the status row of `role`:`id` is in `state` ("done", "waiting", ...).
inline bool InState(const std::string& json, const std::string& role, const std::string& state,
                    int id = 0) {
  return std::regex_search(Row(json, role, id), std::regex("\"state\":\\s*\"" + state + "\""));
}

// Status counters come in two forms.
//  - Counter and SumOf, the lenient form, for WaitFor predicates, where a
//    missing row (the process not up yet, or restarting) or key means "not
//    yet": -1.
//  - CounterOf and TotalOf, the failing form, for everything a test asserts
//    on or keeps to compare with later: a missing row or key is a test
//    failure naming role:id, the key and the JSON (at the caller's line), so
//    that EXPECT_NE(pid, old_pid) cannot pass because the process never came
//    back, nor EXPECT_LE(env_steps, ...) because the actor is gone.
// FindCounter and FindSum say which it was (nullopt when missing), for a
// test that allows absence and says so (value_or).

// The integer value of `key` in the row of `role`:`id` (first match, so
// nested "dropped": {...} keys too), or nullopt when the row or the key is
// missing.
inline std::optional<int64_t> FindCounter(const std::string& json, const std::string& role,
                                          const std::string& key, int id = 0) {
  const std::string row = Row(json, role, id);
  std::smatch m;
  if (std::regex_search(row, m, std::regex("\"" + key + "\":\\s*(-?[0-9]+)")))
    return std::stoll(m[1]);
  return std::nullopt;
}

// The sum of the integer values inside the object `"key": {...}` of the row
// of `role`:`id`, or nullopt when the row or the object is missing.
inline std::optional<int64_t> FindSum(const std::string& json, const std::string& role,
                                      const std::string& key, int id = 0) {
  const std::string row = Row(json, role, id);
  std::smatch m;
  if (!std::regex_search(row, m, std::regex("\"" + key + "\":\\s*\\{([^}]*)\\}")))
    return std::nullopt;
  const std::string inner = m[1];
  int64_t sum = 0;
  const std::regex num(":\\s*([0-9]+)");
  for (auto it = std::sregex_iterator(inner.begin(), inner.end(), num);
       it != std::sregex_iterator(); ++it) {
    sum += std::stoll((*it)[1]);
  }
  return sum;
}

// Lenient: FindCounter, or -1 when missing. For WaitFor predicates only.
inline int64_t Counter(const std::string& json, const std::string& role, const std::string& key,
                       int id = 0) {
  return FindCounter(json, role, key, id).value_or(-1);
}

// Lenient: FindSum, or -1 when missing. For WaitFor predicates only.
inline int64_t SumOf(const std::string& json, const std::string& role, const std::string& key,
                     int id = 0) {
  return FindSum(json, role, key, id).value_or(-1);
}

// What the failing form returns after recording its failure: far below any
// counter, so that a >=, > or == against a real value fails too; a few sums
// and differences of it stay in range; and its low 32 bits are INT32_MIN, so
// that a cast to pid_t is no pid kill() acts on (not 0, the process group,
// nor -1, every process of the user).
inline constexpr int64_t kMissingCounter = -(int64_t{1} << 61) - (int64_t{1} << 31);

// Why `key` of `role`:`id` is missing from `json`, for the failure message.
inline std::string MissingCounterMessage(const std::string& json, const std::string& role,
                                         const std::string& key, int id, const char* what) {
  const std::string who = role + ":" + std::to_string(id);
  const std::string why = Row(json, role, id).empty()
                              ? "no status row for " + who
                              : "the status row of " + who + " has no " + what + " \"" + key + "\"";
  return why + " (reading " + what + " \"" + key + "\" of " + who +
         "); status JSON: " + (json.empty() ? std::string("(empty)") : json);
}

// Failing: the counter, or a test failure at the caller's line naming
// role:id, key and the JSON, and kMissingCounter.
inline int64_t CounterOf(const std::string& json, const std::string& role, const std::string& key,
                         int id = 0, const char* file = __builtin_FILE(),
                         int line = __builtin_LINE()) {
  if (const auto v = FindCounter(json, role, key, id)) return *v;
  ADD_FAILURE_AT(file, line) << MissingCounterMessage(json, role, key, id, "counter");
  return kMissingCounter;
}

// Failing: the sum of the object `key`, or a test failure at the caller's
// line naming role:id, key and the JSON, and kMissingCounter.
inline int64_t TotalOf(const std::string& json, const std::string& role, const std::string& key,
                       int id = 0, const char* file = __builtin_FILE(),
                       int line = __builtin_LINE()) {
  if (const auto v = FindSum(json, role, key, id)) return *v;
  ADD_FAILURE_AT(file, line) << MissingCounterMessage(json, role, key, id, "counter object");
  return kMissingCounter;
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

// What follows a hand-written cluster { } of reach actors: tiny networks,
// the replay's `limiter` (samples_per_insert, error_buffer) and the learner's
// checkpoint interval.
inline std::string TinyReachTraining(const std::string& limiter, int checkpoint_every_updates) {
  return R"(
env { tasks: "reach" }
sac { num_tasks: 8 batch_size: 32 hidden: 32 }
replay { min_size_to_sample: 200 )" +
         limiter + R"( flush_interval_ms: 50 }
learner { publish_every_updates: 10 checkpoint_every_updates: )" +
         std::to_string(checkpoint_every_updates) + R"( prefetch_batches: 2 }
actor { transitions_per_message: 20 eval_every_episodes: 0 }
)";
}

// replay + learner + one reach actor, tiny networks; `replay` and `actor` are
// the bodies of those sections.
inline std::string ReplayLearnerActor(const std::string& replay, const std::string& actor) {
  return R"(cluster {
  process { role: "replay" }
  process { role: "learner" }
  process { role: "actor" id: 0 }
}
env { tasks: "reach" }
sac { num_tasks: 8 batch_size: 32 hidden: 32 }
replay { min_size_to_sample: 200 )" +
         replay + R"( flush_interval_ms: 50 }
learner { publish_every_updates: 50 checkpoint_every_updates: 100000 prefetch_batches: 2 }
actor { eval_every_episodes: 0 )" +
         actor + " }\n";
}

class ClusterTest : public ::testing::Test {
 protected:
  // `body` is the config after run_id and dds; `dds_fields` go into dds { }.
  void WriteConfig(const std::string& run_id, int salt, const std::string& body,
                   const std::string& dds_fields = "") {
    dir_ = fs::temp_directory_path() /
           ("mtq_res_" + RunTag() + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    config_ = (dir_ / "tiny.pbtxt").string();
    domain_ = UniqueDomain(salt);
    run_id_ = run_id;
    WriteFile(config_, "run_id: \"" + run_id + "\"\ndds { domain_id: " + std::to_string(domain_) +
                           " " + dds_fields + " }\n" + body);
    run_dir_ = (dir_ / "run").string();
    processes_.clear();
    const std::regex process_re("process \\{ role: \"(\\w+)\"(?: id: (\\d+))?");
    for (auto it = std::sregex_iterator(body.begin(), body.end(), process_re);
         it != std::sregex_iterator(); ++it) {
      processes_.emplace_back((*it)[1], (*it)[2].matched ? std::stoi((*it)[2]) : 0);
    }
  }
  void TearDown() override {
    monitor_.reset();  // before its participant
    participant_.reset();
    if (!run_dir_.empty()) Mtq("down");
    if (!dir_.empty() && !HasFailure()) fs::remove_all(dir_);
  }
  // Runs `launch/mtq <args> --run-dir <run_dir>`; returns (rc, stdout+stderr).
  std::pair<int, std::string> Mtq(const std::string& args) {
    return RunCapture("MTQ_NO_CURRENT_LINK=1 MTQ_BIN=" + BinDir() + " " + kRoot + "/launch/mtq " +
                      args + " --run-dir " + run_dir_ + " 2>&1");
  }
  void Up() {
    // The tests write and watch from participants of their own: security off.
    const auto [rc, out] = Mtq("up " + config_ + " --detach --insecure");
    ASSERT_EQ(rc, 0) << out;
  }
  // `launch/mtq status --json`: for the tests of that command and of what the
  // launcher lists. Each call is a launcher, an mtq-status and a DDS
  // discovery: seconds on a loaded machine.
  std::string Status() {
    return RunCapture("MTQ_BIN=" + BinDir() + " " + kRoot +
                      "/launch/mtq status --json --wait-ms 3000 --run-dir " + run_dir_)
        .second;
  }
  // The statuses an in-process monitor has seen on mtq/status in the last
  // kFreshFor (processes publish every 0.5 s; a killed one's last status ages
  // out, as it drops out of `mtq status`), as `mtq-status --json` prints them
  // (tools::StatusesToJson). It waits up to 3 s for a fresh row of each
  // (role, id) of the config's layout. Milliseconds, not a process start per
  // poll, so the waits below see a counter cross a threshold within ~0.5 s
  // even under load.
  std::string LiveStatus() {
    if (!monitor_) {
      config::DdsConfig dds_config;
      dds_config.set_domain_id(domain_);
      dds_config.set_profiles_file(kRoot + "/deploy/dds_profiles.xml");
      // UDP only: a test-process participant on shared memory kept a killed
      // process's port in use past `fastdds shm clean`, so the restarted
      // process stayed deaf (the replay-kill test stalled in 4 runs of 6).
      dds_config.set_participant_profile("mtq_participant_udp");
      if (!security_dir_.empty()) {  // as `mtq status` would: the monitor's identity
        dds_config.mutable_security()->set_enabled(true);
        dds_config.mutable_security()->set_dir(security_dir_);
        dds_config.mutable_security()->set_identity(dds::kMonitorIdentity);
      }
      participant_ = std::make_unique<dds::Participant>(dds_config);
      monitor_ = std::make_unique<tools::StatusMonitor>(*participant_, run_id_);
    }
    constexpr uint64_t kFreshFor = 1'500'000'000;  // ns
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(3);
    std::vector<tools::ProcessStatus> fresh;
    while (true) {
      fresh.clear();
      const uint64_t now = dds::NowNs();
      for (auto& s : monitor_->Snapshot()) {
        if (s.stamp_ns + kFreshFor >= now) fresh.push_back(std::move(s));
      }
      const bool all_in = std::all_of(processes_.begin(), processes_.end(), [&](const auto& p) {
        return std::any_of(fresh.begin(), fresh.end(), [&](const tools::ProcessStatus& st) {
          return st.role == p.first && static_cast<int>(st.id) == p.second;
        });
      });
      if (all_in || std::chrono::steady_clock::now() > until) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return tools::StatusesToJson(fresh);
  }
  // Polls LiveStatus until pred(json) or the deadline; returns the last json.
  template <typename Pred>
  std::string WaitFor(Pred pred, int seconds) {
    return WaitFor(pred, seconds, [this] { return LiveStatus(); });
  }
  // The same over another status source (the launcher's Status, say).
  template <typename Pred, typename Source>
  std::string WaitFor(Pred pred, int seconds, Source source) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
    std::string json;
    while (true) {
      json = source();
      if (pred(json) || std::chrono::steady_clock::now() > until) return json;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  fs::path dir_;
  std::string config_, run_dir_, run_id_;
  std::string security_dir_;  // LiveStatus joins with its monitor identity when set
  int domain_ = 0;
  std::vector<std::pair<std::string, int>> processes_;  // (role, id) of the config's layout
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<tools::StatusMonitor> monitor_;
};

}  // namespace mtq::testing

#endif  // MTQ_TESTS_COMMON_CLUSTER_H_
