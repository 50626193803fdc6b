// A cluster across real network stacks: three test hosts made by
// tests/network/hosts.sh (network namespaces on one bridge, each with its own
// /dev/shm and host name), one launcher per host (`launch/mtq up --host H`),
// discovery by multicast or through a Fast DDS discovery server with
// multicast switched off on the links. Needs root (skipped otherwise).
#include <unistd.h>

#include <chrono>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>

#include <gtest/gtest.h>

#include "tests/common/cluster.h"

namespace mtq::testing {
namespace {

const std::string kHosts = kRoot + "/tests/network/hosts.sh";
// The test hosts' links are the test's own: the cluster runs open on them.
const std::string kOpenMulticast = "insecure_network: true discovery { mode: MULTICAST }";

class HostsTest : public ClusterTest {
 protected:
  void SetUp() override {
    if (::geteuid() != 0) GTEST_SKIP() << "network namespaces need root";
    if (RunCapture("command -v ip nsenter unshare >/dev/null").first != 0) {
      GTEST_SKIP() << "needs iproute2 and util-linux";
    }
    // A name of this run's own (12 characters: the bridge NAME-br is an
    // interface name, at most 15): hosts.sh refuses one that is taken
    // (exit 3, nothing made), and picks a subnet no other set holds.
    int rc = 3;
    std::string out;
    for (int attempt = 0; attempt < 5 && rc == 3; ++attempt) {
      name_ = ShortUniqueName("mtq", 12);
      private_ = "/tmp/mtq-host-disk-" + name_;
      std::tie(rc, out) =
          RunCapture("PRIVATE=" + private_ + " " + kHosts + " up " + name_ + " 4 2>&1");
    }
    ASSERT_EQ(rc, 0) << out;
    up_ = true;
  }
  void TearDown() override {
    if (!up_) return;
    for (const char* h : {"a", "b", "c", "d"}) OnHost(h, "down");
    RunCapture(kHosts + " down " + name_);
    fs::remove_all(private_ + "-keys");
    std::error_code ec;
    fs::remove(private_, ec);  // the hosts' disks' mount point, empty once they are down
    run_dir_.clear();          // the hosts' launchers were taken down above
    ClusterTest::TearDown();
  }
  std::string Ip(const std::string& host) {
    std::string ip = RunCapture(kHosts + " ip " + name_ + " " + host).second;
    return ip.substr(0, ip.find('\n'));
  }
  std::string RunDir(const std::string& host) { return (dir_ / ("run-" + host)).string(); }
  // `launch/mtq ARGS --run-dir <host's>` on the host.
  std::pair<int, std::string> OnHost(const std::string& host, const std::string& args) {
    return RunCapture(kHosts + " exec " + name_ + " " + host +
                      " env MTQ_NO_CURRENT_LINK=1 MTQ_BIN=" + BinDir() + " " + kRoot +
                      "/launch/mtq " + args + " --run-dir " + RunDir(host) + " 2>&1");
  }
  void UpOn(const std::string& host) {
    const auto [rc, out] = OnHost(host, "up " + config_ + " --host " + host + " --detach");
    ASSERT_EQ(rc, 0) << "up on " << host << ": " << out;
  }
  // `launch/mtq status --json` on host `from`: every process of every host.
  std::string StatusOn(const std::string& from) {
    return OnHost(from, "status --json --wait-ms 3000").second;
  }
  // The layout: replay and learner on a, actor 0 on b, actor 1 on c.
  std::string Layout(const std::string& extra_process) {
    return "cluster {\n" + extra_process +
           R"(  process { role: "replay" host: "a" }
  process { role: "learner" host: "a" }
  process { role: "actor" id: 0 host: "b" }
  process { role: "actor" id: 1 host: "c" }
})" + TinyReachTraining("samples_per_insert: 1 error_buffer: 2000", 100000);
  }
  // Both actors' transitions stored, the policy at both, seen from host c.
  void ExpectTraining(const std::string& why) {
    SCOPED_TRACE(why);
    const std::string json = WaitFor(
        [](const std::string& j) {
          return Counter(j, "replay", "actors") >= 2 &&
                 Counter(j, "actor", "policy_version", 0) >= 2 &&
                 Counter(j, "actor", "policy_version", 1) >= 2;
        },
        90, [this] { return StatusOn("c"); });
    EXPECT_EQ(CounterOf(json, "replay", "actors"), 2) << json;
    EXPECT_GE(CounterOf(json, "actor", "policy_version", 0), 2) << json;
    EXPECT_GE(CounterOf(json, "actor", "policy_version", 1), 2) << json;
    for (const auto& [role, id] : processes_) {
      if (role == "discovery") continue;
      EXPECT_FALSE(Row(json, role, id).empty())
          << role << ":" << id << " not listed on c: " << json;
    }
  }
  // `launch/mtq ARGS` on the head (host a) with the ssh of the test's keys.
  std::pair<int, std::string> OnHead(const std::string& args) {
    return RunCapture(kHosts + " exec " + name_ +
                      " a env MTQ_NO_CURRENT_LINK=1 MTQ_BIN=" + BinDir() + " MTQ_SSH='" + Ssh() +
                      "' " + kRoot + "/launch/mtq " + args + " 2>&1");
  }
  std::string Ssh() {
    return "ssh -i " + private_ + "-keys/id -o StrictHostKeyChecking=no -o " +
           "UserKnownHostsFile=/dev/null -o BatchMode=yes -o LogLevel=ERROR -o ConnectTimeout=5";
  }
  // The command lines of the mtq processes on `host` (those in its network
  // namespace: the hosts share one process table).
  std::string ProcessesOn(const std::string& host) {
    return RunCapture("for p in $(ip netns pids " + name_ + "-" + host +
                      "); do tr '\\0' ' ' < /proc/$p/cmdline 2>/dev/null; echo; done | "
                      "grep 'bin/mtq-' || true")
        .second;
  }
  std::string name_, private_;
  bool up_ = false;
};

// Two sets of hosts at once, as two runs of these tests make: a name that
// is taken is refused (exit 3) with the set that has it left as it was, and
// a second set whose probe starts at the first's subnet gets another one.
TEST_F(HostsTest, TwoSetsOfHostsAtOnceShareNoNameAndNoSubnet) {
  const auto third_byte = [](const std::string& ip) {
    return ip.rfind("10.231.", 0) == 0 ? ip.substr(7, ip.find('.', 7) - 7) : std::string();
  };
  const std::string first = Ip("a");
  const std::string subnet = third_byte(first);
  ASSERT_FALSE(subnet.empty()) << first;
  const auto addr_on_a = [&](const std::string& name) {
    return RunCapture(kHosts + " exec " + name + " a ip -4 -o addr show dev eth0").second;
  };
  {
    const auto [rc, out] = RunCapture(kHosts + " up " + name_ + " 2 2>&1");
    EXPECT_EQ(rc, 3) << out;
    EXPECT_NE(out.find("exist already"), std::string::npos) << out;
  }
  EXPECT_EQ(Ip("a"), first);
  EXPECT_NE(addr_on_a(name_).find(first + "/24"), std::string::npos) << addr_on_a(name_);

  struct Down {
    std::string name;
    ~Down() {
      if (!name.empty()) RunCapture(kHosts + " down " + name);
    }
  } down;
  const std::string other = ShortUniqueName("mtq", 12);
  const auto [rc, out] =
      RunCapture("SUBNET_FROM=" + subnet + " " + kHosts + " up " + other + " 2 2>&1");
  ASSERT_EQ(rc, 0) << out;
  down.name = other;
  std::string second = RunCapture(kHosts + " ip " + other + " a").second;
  second = second.substr(0, second.find('\n'));
  EXPECT_FALSE(third_byte(second).empty()) << second;
  EXPECT_NE(third_byte(second), subnet) << "two sets of hosts on 10.231." << subnet << ".0/24";
  EXPECT_NE(addr_on_a(other).find(second + "/24"), std::string::npos) << addr_on_a(other);
  EXPECT_NE(addr_on_a(name_).find(first + "/24"), std::string::npos) << addr_on_a(name_);
}

TEST_F(HostsTest, MulticastDiscoveryJoinsThreeHosts) {
  WriteConfig("hosts-mc", 60, Layout(""), kOpenMulticast);
  for (const char* h : {"a", "b", "c"}) UpOn(h);
  ExpectTraining("multicast");
  // Each host's processes keep their shared-memory ports in the host's own
  // /dev/shm, which no other host sees.
  const std::string shm_a = RunCapture(kHosts + " exec " + name_ + " a ls /dev/shm").second;
  EXPECT_NE(shm_a.find("fastrtps_port"), std::string::npos) << shm_a;
  const std::string shm_root = RunCapture("ls /dev/shm").second;
  const std::string first = shm_a.substr(0, shm_a.find('\n'));
  EXPECT_EQ(shm_root.find(first), std::string::npos) << first << " is in this machine's /dev/shm";
}

// The control of the test below: without multicast on the links, simple
// discovery finds no one across hosts.
TEST_F(HostsTest, WithoutMulticastSimpleDiscoveryFindsNoOne) {
  WriteConfig("hosts-nomc", 62, Layout(""), kOpenMulticast);
  ASSERT_EQ(RunCapture(kHosts + " multicast " + name_ + " off").first, 0);
  UpOn("a");
  UpOn("b");
  std::this_thread::sleep_for(std::chrono::seconds(8));
  const std::string on_a = StatusOn("a");
  EXPECT_FALSE(Row(on_a, "replay").empty()) << on_a;
  EXPECT_TRUE(Row(on_a, "actor", 0).empty()) << "host b's actor was discovered: " << on_a;
  EXPECT_EQ(CounterOf(on_a, "replay", "actors"), 0) << on_a;
  // The control: host b's actor runs all along, seen from b itself.
  const std::string on_b = StatusOn("b");
  EXPECT_FALSE(Row(on_b, "actor", 0).empty()) << "host b's actor is not running: " << on_b;
}

TEST_F(HostsTest, StaticPeersJoinThemWithoutMulticast) {
  WriteConfig("hosts-peers", 65, Layout(""),
              "insecure_network: true discovery { mode: PEERS peers: \"" + Ip("a") +
                  "\" peers: \"" + Ip("b") + "\" peers: \"" + Ip("c") + "\" }");
  ASSERT_EQ(RunCapture(kHosts + " multicast " + name_ + " off").first, 0);
  for (const char* h : {"a", "b", "c"}) UpOn(h);
  ExpectTraining("static peers, multicast off");
}

TEST_F(HostsTest, ADiscoveryServerJoinsThemWithoutMulticastAndSurvivesARestart) {
  const std::string server = Ip("a") + ":11811";
  WriteConfig("hosts-ds", 61, Layout("  process { role: \"discovery\" host: \"a\" }\n"),
              "insecure_network: true discovery { mode: SERVER servers: \"" + server + "\" }");
  ASSERT_EQ(RunCapture(kHosts + " multicast " + name_ + " off").first, 0);
  UpOn("a");
  UpOn("b");
  // Host c's actor joins later, after the server was killed and restarted.
  {
    const std::string json =
        WaitFor([](const std::string& j) { return Counter(j, "actor", "policy_version", 0) >= 2; },
                90, [this] { return StatusOn("a"); });
    ASSERT_GE(CounterOf(json, "actor", "policy_version", 0), 2) << json;
  }
  const auto [rc, out] = OnHost("a", "restart discovery:0");
  ASSERT_EQ(rc, 0) << out;
  // The matched processes keep exchanging data. The baseline is read once
  // actor 0 is listed again (a status right after the restart may find
  // it not yet, through the new server): an absent row is no baseline.
  const std::string after_restart =
      WaitFor([](const std::string& j) { return Counter(j, "actor", "policy_version", 0) >= 0; },
              30, [this] { return StatusOn("a"); });
  const int64_t version = CounterOf(after_restart, "actor", "policy_version", 0);
  const std::string json = WaitFor(
      [&](const std::string& j) { return Counter(j, "actor", "policy_version", 0) > version + 2; },
      60, [this] { return StatusOn("a"); });
  EXPECT_GT(CounterOf(json, "actor", "policy_version", 0), version + 2) << json;
  UpOn("c");
  ExpectTraining("discovery server, multicast off, restarted before c joined");
}

// One command on the head node starts every host over ssh; status from any
// host lists every process; restart reaches a remote process; down on the
// head leaves no process on any host. Each host has its own disk for the run
// folder (hosts.sh PRIVATE), whose path is the same everywhere.
TEST_F(HostsTest, OneCommandOnTheHeadStartsEveryHostOverSshAddsRemovesAndStopsThem) {
  if (RunCapture("command -v sshd ssh ssh-keygen >/dev/null || test -x /usr/sbin/sshd").first != 0)
    GTEST_SKIP() << "needs openssh-server and openssh-client";
  const auto [sshd_rc, sshd] =
      RunCapture(kHosts + " sshd " + name_ + " " + private_ + "-keys 2>&1");
  ASSERT_EQ(sshd_rc, 0) << sshd;
  const std::string a = Ip("a"), b = "root@" + Ip("b"), c = "root@" + Ip("c");
  std::string layout = Layout("");
  for (const auto& [from, to] :
       {std::pair<std::string, std::string>{"host: \"a\"", "host: \"" + a + "\""},
        {"host: \"b\"", "host: \"" + b + "\""},
        {"host: \"c\"", "host: \"" + c + "\""}}) {
    for (size_t at; (at = layout.find(from)) != std::string::npos;)
      layout.replace(at, from.size(), to);
  }
  WriteConfig("hosts-ssh", 63, layout, kOpenMulticast);
  const std::string run = private_ + "/run";
  {
    const auto [rc, out] =
        OnHead("up " + config_ + " --ssh --host " + a + " --detach --run-dir " + run);
    ASSERT_EQ(rc, 0) << out;
  }
  for (const char* h : {"b", "c"}) {
    EXPECT_NE(ProcessesOn(h).find("mtq-actor"), std::string::npos) << "no actor on " << h;
  }
  const auto status_on_c = [&] {
    return RunCapture(kHosts + " exec " + name_ + " c env MTQ_BIN=" + BinDir() + " " + kRoot +
                      "/launch/mtq status --json --wait-ms 3000 --run-dir " + run)
        .second;
  };
  std::string json = WaitFor(
      [](const std::string& j) {
        return Counter(j, "replay", "actors") >= 2 &&
               Counter(j, "actor", "policy_version", 0) >= 2 &&
               Counter(j, "actor", "policy_version", 1) >= 2;
      },
      90, status_on_c);
  EXPECT_EQ(CounterOf(json, "replay", "actors"), 2) << json;
  for (const auto& [role, id] : processes_) {
    EXPECT_FALSE(Row(json, role, id).empty()) << role << ":" << id << " not listed on c: " << json;
  }
  // restart on the head reaches actor 0 on b.
  const int64_t old_pid = CounterOf(json, "actor", "pid", 0);
  {
    const auto [rc, out] = OnHead("restart actor:0 --run-dir " + run);
    EXPECT_EQ(rc, 0) << out;
  }
  json = WaitFor(
      [&](const std::string& j) {
        return Counter(j, "actor", "pid", 0) > 0 && Counter(j, "actor", "pid", 0) != old_pid;
      },
      30, status_on_c);
  EXPECT_NE(CounterOf(json, "actor", "pid", 0), old_pid) << json;
  // An actor added on host d (no share yet): its transitions are stored;
  // removed, it stops after its logged batches were acknowledged.
  {
    const auto [rc, out] = OnHead("add actor --host root@" + Ip("d") + " --run-dir " + run);
    ASSERT_EQ(rc, 0) << out;
    EXPECT_NE(out.find("added actor:2"), std::string::npos) << out;
  }
  json = WaitFor([](const std::string& j) { return Counter(j, "replay", "actors") >= 3; }, 60,
                 status_on_c);
  EXPECT_EQ(CounterOf(json, "replay", "actors"), 3) << json;
  {
    const auto [rc, out] = OnHead("remove actor:2 --run-dir " + run);
    EXPECT_EQ(rc, 0) << out;
  }
  EXPECT_EQ(ProcessesOn("d"), "") << "actor 2 still runs on d";
  const std::string log =
      RunCapture(kHosts + " exec " + name_ + " d cat " + run + "/logs/actor-2.log").second;
  std::smatch sent;
  ASSERT_TRUE(std::regex_search(log, sent, std::regex("\\((\\d+) transitions sent\\)"))) << log;
  const std::regex ledger(
      "\"actor\": 2, \"first_seq\": \\d+, \"next_seq\": \\d+, \"accepted\": (\\d+)");
  json = WaitFor(
      [&](const std::string& j) {
        std::smatch m;
        return std::regex_search(j, m, ledger) && m[1] == sent[1].str();
      },
      20, status_on_c);
  std::smatch stored;
  ASSERT_TRUE(std::regex_search(json, stored, ledger)) << json;
  EXPECT_EQ(stored[1].str(), sent[1].str())
      << "the removed actor's transitions were not all stored";
  EXPECT_EQ(CounterOf(json, "replay", "gaps"), 0) << json;

  {
    const auto [rc, out] = OnHead("down --run-dir " + run);
    EXPECT_EQ(rc, 0) << out;
  }
  for (const char* h : {"a", "b", "c", "d"}) {
    EXPECT_EQ(ProcessesOn(h), "") << "left running on " << h;
  }
}

// Host b's link down for 10 s, then up: the replay server keeps training on
// c's data; b's actor waits, then resends; every transition of both actors is
// stored exactly once (the replay's sequence ledger).
TEST_F(HostsTest, AHostThatDropsOutAndComesBackLosesAndDuplicatesNothing) {
  constexpr int kSteps = 200000;  // enough for c to go on acting through b's outage
  std::string layout = Layout("");
  layout.replace(layout.find("actor { "), 8,
                 "actor { max_env_steps: " + std::to_string(kSteps) + " ");
  WriteConfig("hosts-link", 64, layout, kOpenMulticast);
  for (const char* h : {"a", "b", "c"}) UpOn(h);
  std::string json =
      WaitFor([](const std::string& j) { return Counter(j, "replay", "actors") >= 2; }, 90,
              [this] { return StatusOn("a"); });
  ASSERT_EQ(CounterOf(json, "replay", "actors"), 2) << json;
  ASSERT_EQ(RunCapture(kHosts + " link " + name_ + " b down").first, 0);
  std::this_thread::sleep_for(std::chrono::seconds(4));  // b's lease runs out (3 s)
  const std::string before = StatusOn("a");
  std::this_thread::sleep_for(std::chrono::seconds(6));
  const std::string during = StatusOn("a");
  EXPECT_TRUE(Row(during, "actor", 0).empty()) << "b is still seen: " << during;
  EXPECT_GT(CounterOf(during, "replay", "inserts"), CounterOf(before, "replay", "inserts"))
      << "c's data stopped arriving: " << during;
  EXPECT_GT(CounterOf(during, "learner", "update_step"),
            CounterOf(before, "learner", "update_step"))
      << "the learner stopped while b was away: " << during;
  ASSERT_EQ(RunCapture(kHosts + " link " + name_ + " b up").first, 0);
  // The actors stop at max_env_steps and exit once drained; the replay's
  // ledger holds what they sent.
  json =
      WaitFor([](const std::string& j) { return Counter(j, "replay", "accepted") >= 2 * kSteps; },
              180, [this] { return StatusOn("a"); });
  EXPECT_EQ(CounterOf(json, "replay", "accepted"), 2 * kSteps) << json;
  EXPECT_EQ(CounterOf(json, "replay", "gaps"), 0) << json;
  EXPECT_EQ(CounterOf(json, "replay", "inserts"), 2 * kSteps) << "stored twice: " << json;
  // b resent its last batches when the replay server came back into view.
  const int64_t duplicates = CounterOf(json, "replay", "duplicates");
  EXPECT_GT(duplicates, 0) << "b resent nothing after its link came back: " << json;
  std::printf("link down 10 s: %lld resent transitions dropped as duplicates\n",
              static_cast<long long>(duplicates));
}

// As shipped (dds.discovery.mode HOST, the default) a cluster is reachable
// from no other host. Host a runs two clusters at once: one as shipped and,
// as the positive control in the same window, one opened with
// dds.insecure_network. An outsider on host b with the run id finds the open
// one by multicast and finds nothing of the shipped one, by multicast or by
// unicast to a's address; on a, the shipped cluster's sockets are all on the
// loopback address.
TEST_F(HostsTest, AsShippedAClusterIsReachableFromNoOtherHost) {
  const std::string beats = "cluster { process { role: \"heartbeat\" id: 0 } }\n";
  WriteConfig("outsider", 66, beats, kOpenMulticast);
  const std::string open_config = config_;
  const int open_domain = domain_;
  const int shipped_domain = UniqueDomain(67);
  const std::string shipped_config = (dir_ / "shipped.pbtxt").string();
  WriteFile(shipped_config, "run_id: \"outsider\"\ndds { domain_id: " +
                                std::to_string(shipped_domain) + " }\n" + beats);
  const auto up = [&](const std::string& config, const std::string& run) {
    const auto [rc, out] = RunCapture(kHosts + " exec " + name_ + " a env MTQ_NO_CURRENT_LINK=1 " +
                                      "MTQ_BIN=" + BinDir() + " " + kRoot + "/launch/mtq up " +
                                      config + " --detach --run-dir " + run + " 2>&1");
    EXPECT_EQ(rc, 0) << out;
    return out;
  };
  const std::string open_run = (dir_ / "run-a-open").string();
  const std::string shipped_run = (dir_ / "run-a").string();
  EXPECT_NE(up(open_config, open_run).find("WARNING: dds.insecure_network: true"),
            std::string::npos);
  EXPECT_EQ(up(shipped_config, shipped_run).find("WARNING"), std::string::npos);
  // Host a's own view: both clusters beat.
  const auto status_on_a = [&](const std::string& run) {
    return RunCapture(kHosts + " exec " + name_ + " a env MTQ_BIN=" + BinDir() + " " + kRoot +
                      "/launch/mtq status --json --wait-ms 2000 --run-dir " + run + " 2>&1")
        .second;
  };
  const std::string shipped_a =
      WaitFor([](const std::string& j) { return Counter(j, "heartbeat", "beats") > 0; }, 30,
              [&] { return status_on_a(shipped_run); });
  ASSERT_GT(CounterOf(shipped_a, "heartbeat", "beats"), 0) << shipped_a;
  const std::string open_a = status_on_a(open_run);
  ASSERT_GT(CounterOf(open_a, "heartbeat", "beats"), 0) << open_a;

  // The outsider: mtq-status on b, the run id known, its own discovery.
  const auto outsider = [&](int domain, const std::string& discovery) {
    const std::string cfg = (dir_ / ("outsider-" + std::to_string(domain) + ".pbtxt")).string();
    WriteFile(cfg, "run_id: \"outsider\"\ndds { domain_id: " + std::to_string(domain) +
                       " insecure_network: true discovery { " + discovery + " } }\n");
    return RunCapture(kHosts + " exec " + name_ + " b " + BinDir() + "/mtq-status --config " + cfg +
                      " --run-dir " + (dir_ / "tmp-b").string() +
                      " --json --wait-ms 6000 --log-level error 2>&1")
        .second;
  };
  fs::create_directories(dir_ / "tmp-b");
  const auto start = std::chrono::steady_clock::now();
  const std::string sees_open = outsider(open_domain, "mode: MULTICAST");
  const double window =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_FALSE(Row(sees_open, "heartbeat", 0).empty())
      << "control: the outsider found no open cluster on a: " << sees_open;
  const std::string by_multicast = outsider(shipped_domain, "mode: MULTICAST");
  EXPECT_TRUE(Row(by_multicast, "heartbeat", 0).empty()) << by_multicast;
  const std::string by_unicast = outsider(shipped_domain, "mode: PEERS peers: \"" + Ip("a") + "\"");
  EXPECT_TRUE(Row(by_unicast, "heartbeat", 0).empty()) << by_unicast;
  std::printf("the outsider found the open cluster in a %.1f s window, the shipped one never\n",
              window);

  // The sockets: every UDP socket of the shipped heartbeat on 127.0.0.1,
  // the open one's not only there.
  const auto sockets_of = [&](int64_t pid) {
    return RunCapture(kHosts + " exec " + name_ +
                      " a ss -Hulnp | grep 'pid=" + std::to_string(pid) + ",' | awk '{print $4}'")
        .second;
  };
  const std::string shipped_sockets = sockets_of(CounterOf(shipped_a, "heartbeat", "pid"));
  ASSERT_FALSE(shipped_sockets.empty());
  std::istringstream lines(shipped_sockets);
  for (std::string line; std::getline(lines, line);) {
    EXPECT_EQ(line.rfind("127.0.0.1:", 0), 0u) << "bound beyond the loopback: " << line;
  }
  const std::string open_sockets = sockets_of(CounterOf(open_a, "heartbeat", "pid"));
  EXPECT_NE(open_sockets.find("0.0.0.0:"), std::string::npos)
      << "control: the open cluster listens on every interface: " << open_sockets;
  for (const std::string& run : {open_run, shipped_run}) {
    RunCapture(kHosts + " exec " + name_ + " a env MTQ_BIN=" + BinDir() + " " + kRoot +
               "/launch/mtq down --run-dir " + run + " 2>&1");
  }
}

}  // namespace
}  // namespace mtq::testing
