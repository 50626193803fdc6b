// DDS Security against real processes: the security folder made by
// `launch/mtq security init`, a cluster that trains with it on, participants
// without certificates, from another CA or with the monitor's permissions,
// an authenticated actor sending malformed samples, and the files a process
// refuses to start with (naming the file).
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <limits>
#include <random>
#include <thread>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <gtest/gtest.h>

#include "core/batch.h"
#include "core/dds.h"
#include "core/dds_security.h"
#include "core/wire_codec.h"
#include "tests/common/batches.h"
#include "tests/common/cluster.h"

namespace mtq::testing {
namespace {

using namespace std::chrono_literals;

// As an actor does: a write that timed out on its full history (KEEP_ALL,
// 8 samples, 1 s) is tried again rather than dropped.
template <class Writer, class Sample>
void WriteUntilTaken(Writer& writer, Sample& sample) {
  for (int tries = 0; tries < 30 && !writer.Write(sample); ++tries) {
  }
}

// What the replay server counted and dropped (its reader's and its store's),
// lenient, for WaitFor predicates: below 0 while a count is missing.
int64_t ReplayDrops(const std::string& json) {
  return SumOf(json, "replay", "dropped") + SumOf(json, "replay", "store_dropped");
}

// The same for the checks: a missing count is a failure at the caller's line.
int64_t ReplayDropsOf(const std::string& json, const char* file = __builtin_FILE(),
                      int line = __builtin_LINE()) {
  return TotalOf(json, "replay", "dropped", 0, file, line) +
         TotalOf(json, "replay", "store_dropped", 0, file, line);
}

// n plausible transitions of task 0 from `first_seq` on.
wire::TransitionBatch Batch(int n, uint64_t first_seq) {
  wire::TransitionBatch w;
  BatchToWire(MakeBatch(n, 0, 1.f), first_seq, &w);
  return w;
}

class SecurityTest : public ClusterTest {
 protected:
  void TearDown() override {
    ClusterTest::TearDown();
    for (const auto& d : made_) {
      if (!HasFailure()) fs::remove_all(d);
    }
  }
  // A fresh folder for `launch/mtq security init` (outside the cluster's dir_,
  // which WriteConfig clears).
  std::string SecurityDir(const std::string& name) {
    const fs::path d = fs::temp_directory_path() /
                       ("mtq_sec_" + RunTag() + "_" + name + "_" +
                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(d);
    made_.push_back(d);
    return d.string();
  }
  // `launch/mtq security ARGS`: (rc, stdout + stderr).
  std::pair<int, std::string> Security(const std::string& args) {
    return RunCapture("MTQ_BIN=" + BinDir() + " " + kRoot + "/launch/mtq security " + args +
                      " 2>&1");
  }
  std::string SecuredDds(const std::string& dir) {
    return "security { enabled: true dir: \"" + dir + "\" }";
  }
  // The DDS settings of an in-test participant on the cluster's domain (UDP,
  // as LiveStatus), with `identity` of `dir` or without security when dir is "".
  config::DdsConfig TestDds(const std::string& dir, const std::string& identity) {
    config::DdsConfig c;
    c.set_domain_id(static_cast<uint32_t>(domain_));
    c.set_profiles_file(kRoot + "/deploy/dds_profiles.xml");
    c.set_participant_profile("mtq_participant_udp");
    if (!dir.empty()) {
      c.mutable_security()->set_enabled(true);
      c.mutable_security()->set_dir(dir);
      c.mutable_security()->set_identity(identity);
    }
    return c;
  }
  // Runs `bin` with the config (and --id) for at most a few seconds: (rc, output).
  std::pair<int, std::string> Start(const std::string& bin, const std::string& config, int id) {
    return RunCapture("timeout 20 " + BinDir() + "/" + bin + " --config " + config + " --id " +
                      std::to_string(id) + " --run-dir " + (dir_ / "refused").string() + " 2>&1");
  }
  std::vector<fs::path> made_;
};

TEST_F(SecurityTest, InitMakesOneIdentityPerProcessWithItsRolesGrants) {
  const std::string sec = SecurityDir("init");
  WriteConfig("sec-init", 50, TinyFourRoleCluster("", 1000));
  const auto [rc, out] = Security("init " + sec + " actor:7 --config " + config_);
  ASSERT_EQ(rc, 0) << out;
  for (const char* name :
       {"replay-0", "learner-0", "actor-0", "discriminator-0", "actor-7", "monitor", "operator"}) {
    const fs::path d = fs::path(sec) / "identities" / name;
    for (const char* f : {"cert.pem", "key.pem", "permissions.p7s"}) {
      EXPECT_TRUE(fs::exists(d / f)) << d / f;
    }
    EXPECT_EQ(fs::status(d / "key.pem").permissions() & fs::perms::others_read, fs::perms::none);
  }
  const std::string actor = ReadFile(sec + "/identities/actor-0/permissions.xml");
  EXPECT_NE(actor.find("<subject_name>CN=actor-0,O=mtqwale</subject_name>"), std::string::npos);
  const std::string publish = actor.substr(0, actor.find("<subscribe>"));
  EXPECT_NE(publish.find("<topic>mtq/transitions</topic>"), std::string::npos) << actor;
  EXPECT_EQ(publish.find("<topic>mtq/policy</topic>"), std::string::npos) << actor;
  const std::string monitor = ReadFile(sec + "/identities/monitor/permissions.xml");
  EXPECT_EQ(monitor.find("<publish>"), std::string::npos) << monitor;
  // Every file the processes load passes the check Fast DDS would make.
  for (const char* who : {"replay-0", "actor-7", "monitor"}) {
    config::DdsSecurity s;
    s.set_dir(sec);
    s.set_identity(who);
    EXPECT_NO_THROW(dds::CheckSecurityFiles(dds::SecurityFilesOf(s))) << who;
  }
  // A second init would replace the CAs under every issued identity: refused.
  EXPECT_EQ(Security("init " + sec).first, 2);
}

TEST_F(SecurityTest, ASecuredClusterTrainsAndTheToolsSeeIt) {
  const std::string sec = SecurityDir("cluster");
  WriteConfig("sec-train", 51,
              TinyFourRoleCluster("samples_per_insert: 1 error_buffer: 2000", 1000),
              SecuredDds(sec));
  ASSERT_EQ(Security("init " + sec + " --config " + config_).first, 0);
  security_dir_ = sec;
  Up();
  std::string json = WaitFor(
      [](const std::string& j) {
        return Counter(j, "actor", "policy_version") >= 3 && Counter(j, "replay", "inserts") > 0 &&
               Counter(j, "discriminator", "updates") > 0;
      },
      180);
  EXPECT_GE(CounterOf(json, "actor", "policy_version"), 3) << json;
  EXPECT_GT(CounterOf(json, "replay", "inserts"), 0) << json;
  EXPECT_GT(CounterOf(json, "discriminator", "updates"), 0) << json;
  const int64_t version = CounterOf(json, "actor", "policy_version");
  json = WaitFor(
      [&](const std::string& j) { return Counter(j, "actor", "policy_version") > version; }, 30);
  EXPECT_GT(CounterOf(json, "actor", "policy_version"), version)
      << "policy versions stopped rising";

  // The launcher's tools join with the monitor identity.
  const std::string status = Status();
  for (const char* role : {"replay", "learner", "actor", "discriminator"}) {
    EXPECT_FALSE(Row(status, role).empty()) << role << " missing from `mtq status`: " << status;
  }
  const auto [hz_rc, hz] = Mtq("topic hz mtq/status --seconds 3 --json");
  EXPECT_EQ(hz_rc, 0) << hz;
  EXPECT_NE(hz.find("\"rate_hz\""), std::string::npos) << hz;

  // mtq-control, as the operator: the replay server and the actor match its command
  // (a new participant's secured handshakes with four processes took over 5 s
  // on a loaded machine).
  const auto [control_rc, control] = RunCapture(
      BinDir() + "/mtq-control --config " + config_ + " --run-dir " + (dir_ / "control").string() +
      " --target replay --command flush --readers 2 --wait-ms 30000 2>&1");
  EXPECT_EQ(control_rc, 0) << control;

  // The monitor's permissions: read, never publish (Fast DDS refuses the writer).
  dds::Participant monitor(TestDds(sec, dds::kMonitorIdentity));
  EXPECT_THROW(dds::Writer<wire::TransitionBatchPubSubType>(monitor, dds::kTransitionsTopic,
                                                            "transitions_writer"),
               dds::DdsError);
  EXPECT_THROW(dds::Writer<wire::WeightsPubSubType>(monitor, dds::kPolicyTopic, "policy_writer"),
               dds::DdsError);
  std::atomic<int> policies{0};
  dds::Reader<wire::WeightsPubSubType> policy(
      monitor, dds::kPolicyTopic, "policy_reader",
      [&](wire::Weights&, const dds::fdds::SampleInfo&) { ++policies; });
  const auto until = std::chrono::steady_clock::now() + 30s;
  while (policies.load() == 0 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_GT(policies.load(), 0) << "the monitor identity could not read mtq/policy; matched "
                                << policy.matched() << " " << LiveStatus();
}

TEST_F(SecurityTest, StrangersSeeNothingAndStoreNothingAnAuthenticatedActorIsStillFiltered) {
  const std::string sec = SecurityDir("main");
  const std::string other = SecurityDir("other");
  WriteConfig(
      "sec-strangers", 52,
      ReplayLearnerActor("samples_per_insert: 1 error_buffer: 2000", "transitions_per_message: 20"),
      SecuredDds(sec));
  ASSERT_EQ(Security("init " + sec + " actor:900 --config " + config_).first, 0);
  ASSERT_EQ(Security("init " + other + " actor:901").first, 0);  // another CA
  security_dir_ = sec;
  Up();
  std::string json = WaitFor(
      [](const std::string& j) {
        return Counter(j, "actor", "policy_version") >= 2 && Counter(j, "replay", "inserts") > 0;
      },
      180);  // a secured cluster under a loaded CI machine: handshakes take tens of seconds
  ASSERT_GE(CounterOf(json, "actor", "policy_version"), 2) << json;
  ASSERT_EQ(CounterOf(json, "replay", "actors"), 1) << json;

  // Participants that must not get in: none, then another CA's certificates.
  // Each beside its positive control in the same window: a reader of its own
  // kind (no certificates; the other CA's monitor) on the same domain, which
  // its writer matches and whose batches it hears.
  struct Intruder {
    const char* what;
    config::DdsConfig dds;
    config::DdsConfig peer;
  };
  const Intruder intruders[] = {
      {"no certificates", TestDds("", ""), TestDds("", "")},
      {"another CA", TestDds(other, "actor-901"), TestDds(other, "monitor")}};
  for (const Intruder& in : intruders) {
    SCOPED_TRACE(in.what);
    dds::Participant peer(in.peer);
    std::atomic<int> heard{0};
    dds::Reader<wire::TransitionBatchPubSubType> control(
        peer, dds::kTransitionsTopic, "transitions_reader",
        [&](wire::TransitionBatch&, const dds::fdds::SampleInfo&) { ++heard; });
    dds::Participant p(in.dds);
    dds::Writer<wire::TransitionBatchPubSubType> transitions(p, dds::kTransitionsTopic,
                                                             "transitions_writer");
    std::atomic<int> policies{0};
    dds::Reader<wire::WeightsPubSubType> policy(
        p, dds::kPolicyTopic, "policy_reader",
        [&](wire::Weights&, const dds::fdds::SampleInfo&) { ++policies; });
    // The window opens once the writer has matched its control reader (in
    // this process, but discovery still takes seconds under load).
    ASSERT_TRUE(transitions.WaitForMatch(1, 30s))
        << "control: the intruder matched not even its own kind";
    const int64_t version = CounterOf(LiveStatus(), "actor", "policy_version");
    const dds::Identity me{run_id_, "actor", 901};
    uint64_t seq = 0;
    const auto until = std::chrono::steady_clock::now() + 5s;
    while (std::chrono::steady_clock::now() < until) {
      wire::TransitionBatch w = Batch(20, 1000 + 20 * seq);
      dds::FillHeader(me, ++seq, 0, &w.header());
      transitions.Write(w);
      std::this_thread::sleep_for(20ms);
    }
    json = WaitFor(
        [&](const std::string& j) { return Counter(j, "actor", "policy_version") > version; }, 20);
    EXPECT_GT(CounterOf(json, "actor", "policy_version"), version) << "the cluster stalled";
    EXPECT_GT(heard.load(), 0) << "control: the intruder's batches reached not even its own kind";
    EXPECT_EQ(transitions.matched(), 1)
        << "the intruder's writer matched more than its control: a replay server";
    EXPECT_EQ(policy.matched(), 0);
    EXPECT_EQ(policies.load(), 0) << "the intruder read policy weights";
    EXPECT_EQ(CounterOf(json, "replay", "actors"), 1)
        << "the intruder's batches were stored: " << json;
    EXPECT_EQ(ReplayDropsOf(json), 0) << json;
  }

  // An authenticated actor identity sending malformed batches: they reach the
  // replay server, which counts and drops them as it would without security,
  // and its good batches are stored.
  dds::Participant p(TestDds(sec, "actor-900"));
  dds::Writer<wire::TransitionBatchPubSubType> transitions(p, dds::kTransitionsTopic,
                                                           "transitions_writer");
  ASSERT_TRUE(transitions.WaitForMatch(1, 20s));
  const dds::Identity me{run_id_, "actor", 900};
  uint64_t seq = 0;
  constexpr int kBad = 30;
  for (int i = 0; i < kBad; ++i) {
    wire::TransitionBatch w = Batch(2, 5000 + 10 * i);
    dds::FillHeader(me, ++seq, 0, &w.header());
    if (i % 3 == 0) w.obs_dim(kObsDim + 1);                                   // wrong dims
    if (i % 3 == 1) w.reward()[0] = std::numeric_limits<float>::quiet_NaN();  // non-finite
    if (i % 3 == 2) w.task()[1] = 99;                                         // unknown task
    WriteUntilTaken(transitions, w);
  }
  wire::TransitionBatch good = Batch(20, 100000);
  dds::FillHeader(me, ++seq, 0, &good.header());
  WriteUntilTaken(transitions, good);
  json = WaitFor(
      [](const std::string& j) {
        return ReplayDrops(j) >= kBad && Counter(j, "replay", "actors") == 2;
      },
      30);
  EXPECT_EQ(ReplayDropsOf(json), kBad) << json;
  EXPECT_EQ(CounterOf(json, "replay", "actors"), 2) << json;
  EXPECT_FALSE(Row(json, "replay").empty()) << "the replay server is gone: " << json;
}

// As shipped: a config that leaves dds.security off runs with the run's own
// CA, made by `launch/mtq up`: identities in RUN/security, the CAs' keys
// beside the run folder (RUN.ca), not in it, and the folder 0700. A
// participant of another program on this host (no certificates, the run id
// known) reads no status and no policy, and its transitions and its `stop *`
// reach no one: the cluster goes on training. The controls, in the same
// window: the launcher's status (the run's monitor identity) lists every
// process, and the stranger's own reader of its own kind hears its commands.
TEST_F(SecurityTest, AsShippedARunHasItsOwnCaAndAStrangerOnThisHostGetsNothing) {
  WriteConfig("sec-shipped", 53,
              ReplayLearnerActor("samples_per_insert: 1 error_buffer: 2000",
                                 "transitions_per_message: 20"));
  const auto [rc, out] = Mtq("up " + config_ + " --detach");
  ASSERT_EQ(rc, 0) << out;
  EXPECT_EQ(out.find("WARNING"), std::string::npos) << out;
  security_dir_ = run_dir_ + "/security";
  EXPECT_NE(ReadFile(run_dir_ + "/config.pbtxt").find("enabled: true"), std::string::npos);
  for (const char* who : {"replay-0", "learner-0", "actor-0", "monitor", "operator"}) {
    EXPECT_TRUE(fs::exists(fs::path(security_dir_) / "identities" / who / "cert.pem")) << who;
  }
  for (const char* key : {"identity_ca.key", "permissions_ca.key"}) {
    EXPECT_TRUE(fs::exists(fs::path(run_dir_ + ".ca") / key)) << key;
    for (const auto& e : fs::recursive_directory_iterator(run_dir_)) {
      EXPECT_NE(e.path().filename(), key) << e.path() << ": a CA key inside the run folder";
    }
  }
  EXPECT_EQ(fs::status(run_dir_).permissions() & fs::perms::all, fs::perms::owner_all);
  std::string json = WaitFor(
      [](const std::string& j) {
        return Counter(j, "actor", "policy_version") >= 2 && Counter(j, "replay", "inserts") > 0;
      },
      180);
  ASSERT_GE(CounterOf(json, "actor", "policy_version"), 2) << json;
  const std::string listed = Status();
  for (const char* role : {"replay", "learner", "actor"}) {
    EXPECT_FALSE(Row(listed, role).empty()) << "control: `mtq status` lists no " << role;
  }

  dds::Participant peer(TestDds("", ""));
  std::atomic<int> heard{0};
  dds::Reader<wire::ControlPubSubType> own_kind(
      peer, dds::kControlTopic, "control_reader",
      [&](wire::Control&, const dds::fdds::SampleInfo&) { ++heard; });
  dds::Participant stranger(TestDds("", ""));
  std::atomic<int> statuses{0}, policies{0};
  dds::Reader<wire::StatusPubSubType> status(
      stranger, dds::kStatusTopic, "status_reader",
      [&](wire::Status&, const dds::fdds::SampleInfo&) { ++statuses; });
  dds::Reader<wire::WeightsPubSubType> policy(
      stranger, dds::kPolicyTopic, "policy_reader",
      [&](wire::Weights&, const dds::fdds::SampleInfo&) { ++policies; });
  dds::Writer<wire::ControlPubSubType> control(stranger, dds::kControlTopic, "control_writer");
  dds::Writer<wire::TransitionBatchPubSubType> transitions(stranger, dds::kTransitionsTopic,
                                                           "transitions_writer");
  ASSERT_TRUE(control.WaitForMatch(1, 30s)) << "control: the stranger matched not even its kind";
  const int64_t version = CounterOf(LiveStatus(), "actor", "policy_version");
  const dds::Identity me{run_id_, "operator", 0};
  uint64_t seq = 0;
  const auto until = std::chrono::steady_clock::now() + 5s;
  while (std::chrono::steady_clock::now() < until) {
    wire::Control stop;
    dds::FillHeader(me, ++seq, 0, &stop.header());
    stop.command("stop");
    stop.target("*");
    control.Write(stop);
    wire::TransitionBatch w = Batch(20, 1000 + 20 * seq);
    dds::FillHeader(dds::Identity{run_id_, "actor", 7}, seq, 0, &w.header());
    transitions.Write(w);
    std::this_thread::sleep_for(50ms);
  }
  json = WaitFor(
      [&](const std::string& j) { return Counter(j, "actor", "policy_version") > version; }, 30);
  EXPECT_GT(CounterOf(json, "actor", "policy_version"), version) << "the cluster stopped";
  for (const char* role : {"replay", "learner", "actor"}) {
    EXPECT_FALSE(Row(json, role).empty()) << role << " is gone: " << json;
  }
  EXPECT_GT(heard.load(), 0) << "control: the stranger's stop reached not even its own kind";
  EXPECT_EQ(control.matched(), 1) << "the stranger's commands matched a process of the run";
  EXPECT_EQ(statuses.load(), 0) << "the stranger read status rows";
  EXPECT_EQ(policies.load(), 0) << "the stranger read policy weights";
  EXPECT_EQ(CounterOf(json, "replay", "actors"), 1) << "the stranger's batches were stored";
}

// Revocation: `security revoke` puts actor-900's certificate into the
// identity CA's list. Its participant, made before, keeps running, but the
// replay server restarted after the revocation (the list is read at start)
// refuses it at the handshake: its batches are not stored and its writer
// matches no one; a new process of the identity refuses to start, naming the
// list. The control, in the same window: actor-901 of the same CA, made the
// same way, is matched and stored.
TEST_F(SecurityTest, ARevokedIdentityIsRefusedByItselfAndByTheRestartedPeers) {
  const std::string sec = SecurityDir("main");
  WriteConfig(
      "sec-revoked", 54,
      ReplayLearnerActor("samples_per_insert: 1 error_buffer: 2000", "transitions_per_message: 20"),
      SecuredDds(sec));
  ASSERT_EQ(Security("init " + sec + " actor:900 actor:901 --config " + config_).first, 0);
  security_dir_ = sec;
  Up();
  std::string json =
      WaitFor([](const std::string& j) { return Counter(j, "replay", "inserts") > 0; }, 180);
  ASSERT_EQ(CounterOf(json, "replay", "actors"), 1) << json;
  struct Sender {
    int id;
    std::unique_ptr<dds::Participant> p;
    std::unique_ptr<dds::Writer<wire::TransitionBatchPubSubType>> w;
  };
  std::vector<Sender> senders;
  for (int id : {900, 901}) {
    Sender s{id, std::make_unique<dds::Participant>(TestDds(sec, "actor-" + std::to_string(id))),
             nullptr};
    s.w = std::make_unique<dds::Writer<wire::TransitionBatchPubSubType>>(
        *s.p, dds::kTransitionsTopic, "transitions_writer");
    senders.push_back(std::move(s));
  }
  const auto [rrc, rout] = Security("revoke " + sec + " actor:900");
  ASSERT_EQ(rrc, 0) << rout;
  const auto [src, sout] = Mtq("restart replay");
  ASSERT_EQ(src, 0) << sout;
  ASSERT_TRUE(senders[1].w->WaitForMatch(1, 60s)) << "control: actor-901 matched no replay";
  uint64_t seq = 0;
  const auto until = std::chrono::steady_clock::now() + 5s;
  while (std::chrono::steady_clock::now() < until) {
    for (Sender& s : senders) {
      wire::TransitionBatch w = Batch(20, 1000 + 20 * seq);
      dds::FillHeader(dds::Identity{run_id_, "actor", static_cast<uint32_t>(s.id)}, ++seq, 0,
                      &w.header());
      s.w->Write(w);
    }
    std::this_thread::sleep_for(20ms);
  }
  json = WaitFor([](const std::string& j) { return Counter(j, "replay", "actors") >= 2; }, 30);
  EXPECT_EQ(CounterOf(json, "replay", "actors"), 2) << "actor-901 (the control) and actor 0 only";
  EXPECT_EQ(senders[0].w->matched(), 0) << "the revoked identity's writer matched a reader";
  // A process of the revoked identity refuses to start, naming the list.
  try {
    dds::Participant revoked(TestDds(sec, "actor-900"));
    ADD_FAILURE() << "a participant of the revoked identity was made";
  } catch (const dds::DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("certificate revoked"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("identity_crl.pem"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(dds::Participant control(TestDds(sec, "actor-901")));
}

// Without multicast, a secured cluster discovers by unicast to its peers (a
// discovery server does not combine with security, docs/hosts.md).
TEST_F(SecurityTest, PeersDiscoveryWorksWithSecurity) {
  const std::string sec = SecurityDir("peers");
  WriteConfig("sec-peers", 54,
              "cluster { process { role: \"heartbeat\" id: 0 } process { role: \"heartbeat\" "
              "id: 1 } }\n",
              SecuredDds(sec) +
                  " participant_profile: \"mtq_participant_udp\" discovery { mode: PEERS peers: "
                  "\"127.0.0.1\" }");
  ASSERT_EQ(Security("init " + sec + " --config " + config_).first, 0);
  Up();
  const std::string json = WaitFor(
      [](const std::string& j) {
        return Counter(j, "heartbeat", "beats", 0) > 0 && Counter(j, "heartbeat", "beats", 1) > 0;
      },
      30, [this] { return Status(); });
  EXPECT_GT(CounterOf(json, "heartbeat", "beats", 0), 0) << json;
  EXPECT_GT(CounterOf(json, "heartbeat", "beats", 1), 0) << json;
}

TEST_F(SecurityTest, AProcessRefusesFilesThatDoNotVerifyAndNamesTheFile) {
  const std::string sec = SecurityDir("refuse");
  const std::string other = SecurityDir("foreign");
  WriteConfig("sec-refuse", 53, "cluster { process { role: \"heartbeat\" } }\n", SecuredDds(sec));
  ASSERT_EQ(Security("init " + sec +
                     " heartbeat:0 heartbeat:1 heartbeat:2 heartbeat:3 "
                     "heartbeat:4 heartbeat:5")
                .first,
            0);
  ASSERT_EQ(Security("init " + other + " heartbeat:0").first, 0);
  const std::string ids = sec + "/identities/";
  // The good identity starts (and stops after a few beats).
  {
    const auto [rc, out] =
        RunCapture("timeout 20 " + BinDir() + "/mtq-heartbeat --config " + config_ +
                   " --beats 3 --run-dir " + (dir_ / "ok").string() + " 2>&1");
    EXPECT_EQ(rc, 0) << out;
  }
  // Whether Fast DDS makes a participant of the identity, without our check
  // in front: one it refuses can reach no peer at all.
  const auto fast_dds_makes = [&](const std::string& identity) {
    config::DdsSecurity s;
    s.set_dir(sec);
    s.set_identity(identity);
    auto* factory = dds::fdds::DomainParticipantFactory::get_instance();
    dds::fdds::DomainParticipantQos qos = factory->get_default_participant_qos();
    dds::AddSecurityProperties(dds::SecurityFilesOf(s), &qos);
    auto* raw = factory->create_participant(static_cast<uint32_t>(domain_), qos);
    if (raw != nullptr) factory->delete_participant(raw);
    return raw != nullptr;
  };
  EXPECT_TRUE(fast_dds_makes("heartbeat-0")) << "control: the good identity";
  // Expired: refused by our check, and by Fast DDS (PKI-DH checks its own
  // certificate's dates as it would a peer's).
  ASSERT_EQ(Security("issue " + sec + " heartbeat:1 --not-before 2020-01-01 --not-after 2020-01-02")
                .first,
            0);
  {
    const auto [rc, out] = Start("mtq-heartbeat", config_, 1);
    EXPECT_EQ(rc, 1) << out;
    EXPECT_NE(out.find(ids + "heartbeat-1/cert.pem: certificate has expired"), std::string::npos)
        << out;
    EXPECT_FALSE(fast_dds_makes("heartbeat-1")) << "Fast DDS accepted an expired certificate";
  }
  // A permissions document edited after signing: heartbeat-2 grants itself mtq/policy.
  {
    const std::string p7s = ids + "heartbeat-2/permissions.p7s";
    std::string text = ReadFile(p7s);
    const std::string grant = "<topic>mtq/status</topic>";
    ASSERT_NE(text.find(grant), std::string::npos);
    text.replace(text.find(grant), grant.size(), "<topic>mtq/policy</topic>");
    WriteFile(p7s, text);
    const auto [rc, out] = Start("mtq-heartbeat", config_, 2);
    EXPECT_EQ(rc, 1) << out;
    EXPECT_NE(out.find(p7s + ": its signature does not verify"), std::string::npos) << out;
    EXPECT_FALSE(fast_dds_makes("heartbeat-2"))
        << "Fast DDS accepted an edited permissions document";
  }
  // Another identity's key.
  fs::copy_file(ids + "heartbeat-4/key.pem", ids + "heartbeat-3/key.pem",
                fs::copy_options::overwrite_existing);
  {
    const auto [rc, out] = Start("mtq-heartbeat", config_, 3);
    EXPECT_EQ(rc, 1) << out;
    EXPECT_NE(out.find(ids + "heartbeat-3/key.pem: is not the key of"), std::string::npos) << out;
  }
  // A certificate (and its key) from another CA.
  for (const char* f : {"cert.pem", "key.pem"}) {
    fs::copy_file(other + "/identities/heartbeat-0/" + f, ids + "heartbeat-4/" + f,
                  fs::copy_options::overwrite_existing);
  }
  {
    const auto [rc, out] = Start("mtq-heartbeat", config_, 4);
    EXPECT_EQ(rc, 1) << out;
    EXPECT_NE(out.find(ids + "heartbeat-4/cert.pem: unable to get local issuer certificate"),
              std::string::npos)
        << out;
  }
  // A missing certificate; and a service refuses before it touches its run folder.
  fs::remove(ids + "heartbeat-5/cert.pem");
  {
    const auto [rc, out] = Start("mtq-heartbeat", config_, 5);
    EXPECT_EQ(rc, 1) << out;
    EXPECT_NE(out.find(ids + "heartbeat-5/cert.pem: missing"), std::string::npos) << out;
  }
  {
    const auto [rc, out] = Start("mtq-replay", config_, 0);  // no replay-0 identity was issued
    EXPECT_EQ(rc, 1) << out;
    EXPECT_NE(out.find(ids + "replay-0/cert.pem: missing"), std::string::npos) << out;
    EXPECT_FALSE(fs::exists(dir_ / "refused" / "replay_wal")) << "the replay server opened its WAL";
  }
}

// Each sample is bound to the certificate that wrote it, checked by the
// receiving process (core/dds_identity.h): actor 0's certificate writing as
// actor 1 (with a first sequence number near 2^63, which would raise actor
// 1's dedupe mark over all its later batches), the discriminator asking as the
// learner, and a heartbeat's status row under another process's name are each
// dropped and counted, beside the same participant writing as itself, which
// is stored, answered and listed.
TEST_F(SecurityTest, EachSampleIsBoundToItsWritersCertificate) {
  const std::string sec = SecurityDir("bound");
  WriteConfig("sec-bound", 55, R"(cluster { process { role: "replay" } }
env { tasks: "reach" }
sac { num_tasks: 8 batch_size: 32 hidden: 32 }
replay { min_size_to_sample: 20 flush_interval_ms: 50 }
)",
              SecuredDds(sec));
  ASSERT_EQ(
      Security("init " + sec + " actor:0 actor:1 discriminator:0 heartbeat:5 --config " + config_)
          .first,
      0);
  security_dir_ = sec;
  Up();
  const auto mismatches = [](const std::string& j) {
    return Counter(j, "replay", "identity_mismatch");  // lenient: -1 while none
  };

  // A batch of 20 written as actor `as` from `first_seq` on.
  using TransitionsWriter = dds::Writer<wire::TransitionBatchPubSubType>;
  const auto write_as = [&](TransitionsWriter& writer, uint32_t as, uint64_t first_seq,
                            uint64_t header_seq) {
    wire::TransitionBatch w = Batch(20, first_seq);
    dds::FillHeader({run_id_, "actor", as}, header_seq, 0, &w.header());
    WriteUntilTaken(writer, w);
  };

  // Actor 0's certificate: as itself (the control), then as actor 1.
  dds::Participant actor0(TestDds(sec, "actor-0"));
  TransitionsWriter transitions(actor0, dds::kTransitionsTopic, "transitions_writer");
  ASSERT_TRUE(transitions.WaitForMatch(1, 30s));
  write_as(transitions, 0, 1000, 1);
  std::string json =
      WaitFor([](const std::string& j) { return Counter(j, "replay", "accepted") >= 20; }, 30);
  ASSERT_EQ(CounterOf(json, "replay", "accepted"), 20) << json;
  write_as(transitions, 1, (1ull << 63) - 100, 2);
  json = WaitFor([&](const std::string& j) { return mismatches(j) >= 1; }, 30);
  EXPECT_EQ(CounterOf(json, "replay", "identity_mismatch"), 1) << json;
  EXPECT_EQ(CounterOf(json, "replay", "actors"), 1) << "actor 1 was stored: " << json;
  // Actor 1's own certificate is still heard from the first sequence number on.
  dds::Participant actor1(TestDds(sec, "actor-1"));
  TransitionsWriter transitions1(actor1, dds::kTransitionsTopic, "transitions_writer");
  ASSERT_TRUE(transitions1.WaitForMatch(1, 30s));
  write_as(transitions1, 1, 1000, 1);
  json = WaitFor([](const std::string& j) { return Counter(j, "replay", "actors") >= 2; }, 30);
  EXPECT_EQ(CounterOf(json, "replay", "actors"), 2) << json;
  EXPECT_EQ(CounterOf(json, "replay", "accepted"), 40) << json;

  // The discriminator's certificate: asking as itself is answered, as the learner dropped.
  dds::Participant disc(TestDds(sec, "discriminator-0"));
  dds::Writer<wire::SampleRequestPubSubType> requests(disc, dds::kSampleRequestTopic,
                                                      "sample_request_writer");
  std::atomic<int> replies{0};
  dds::Reader<wire::SampleReplyPubSubType> reply_reader(
      disc, dds::kSampleReplyTopic, "sample_reply_reader",
      [&](wire::SampleReply&, const dds::fdds::SampleInfo&) { ++replies; });
  ASSERT_TRUE(requests.WaitForMatch(1, 30s));
  ASSERT_TRUE(reply_reader.WaitForMatch(1, 30s));
  const auto ask = [&](const std::string& as, uint64_t id) {
    wire::SampleRequest r;
    dds::FillHeader({run_id_, as, 0}, id, 0, &r.header());
    r.request_id(id);
    r.batch_size(8);
    r.table("online");
    r.task(-1);
    requests.Write(r);
  };
  ask("discriminator", 1);
  for (int i = 0; i < 100 && replies.load() == 0; ++i) std::this_thread::sleep_for(100ms);
  ASSERT_EQ(replies.load(), 1) << "control: the discriminator's own request was not answered";
  ask("learner", 2);
  json = WaitFor([&](const std::string& j) { return mismatches(j) >= 2; }, 30);
  EXPECT_EQ(CounterOf(json, "replay", "identity_mismatch"), 2) << json;
  std::this_thread::sleep_for(1s);
  EXPECT_EQ(replies.load(), 1) << "the request as the learner was answered";

  // A heartbeat's certificate: its own status row is listed, one as learner:0 is not.
  dds::Participant beat(TestDds(sec, "heartbeat-5"));
  {
    dds::StatusReporter own_row(
        beat, {run_id_, "heartbeat", 5}, [] { return "{}"; }, std::chrono::milliseconds(100));
    dds::StatusReporter forged_row(
        beat, {run_id_, "learner", 0}, [] { return "{}"; }, std::chrono::milliseconds(100));
    json = WaitFor([](const std::string& j) { return !Row(j, "heartbeat", 5).empty(); }, 30);
    EXPECT_FALSE(Row(json, "heartbeat", 5).empty()) << "control: " << json;
    EXPECT_TRUE(Row(json, "learner", 0).empty()) << "a forged status row is listed: " << json;
    // mtq status, through mtq-status; it returns once the layout's processes
    // (the replay) are in, so it is asked until the heartbeat's handshake is done.
    const std::string tool =
        WaitFor([](const std::string& j) { return !Row(j, "heartbeat", 5).empty(); }, 60,
                [this] { return Status(); });
    EXPECT_FALSE(Row(tool, "heartbeat", 5).empty()) << tool;
    EXPECT_TRUE(Row(tool, "learner", 0).empty()) << tool;
  }
}

// On the wire (loopback UDP), a secured cluster's samples carry no plaintext
// of theirs: the run id, which every sample header holds, is found in a
// capture of the same cluster without security (the control) and not in one
// with it.
TEST_F(SecurityTest, NoSamplePlaintextOnTheWire) {
  if (RunCapture("command -v tcpdump >/dev/null").first != 0) {
    GTEST_SKIP() << "needs tcpdump (launch/setup.sh --tests installs it)";
  }
  const std::string sec = SecurityDir("wire");
  const auto capture = [&](bool secured) {
    const std::string run_id = std::string("wire-marker-") + (secured ? "sealed" : "open");
    WriteConfig(run_id, 56,
                ReplayLearnerActor("samples_per_insert: 1 error_buffer: 2000",
                                   "transitions_per_message: 20"),
                (secured ? SecuredDds(sec) : std::string()) +
                    " participant_profile: \"mtq_participant_udp\"");
    if (secured) {
      EXPECT_EQ(Security("init " + sec + " --config " + config_).first, 0);
      security_dir_ = sec;
    }
    Up();
    const std::string json = WaitFor(
        [](const std::string& j) { return Counter(j, "actor", "policy_version") >= 2; }, 180);
    EXPECT_GE(CounterOf(json, "actor", "policy_version"), 2) << json;
    const std::string pcap = (dir_ / "lo.pcap").string();
    RunCapture("timeout 5 tcpdump -i lo -U -w " + pcap + " udp 2>/dev/null");
    const std::string bytes = ReadFile(pcap);
    EXPECT_GT(bytes.size(), 10000u) << "captured almost nothing on lo";
    Mtq("down");
    monitor_.reset();
    participant_.reset();
    return bytes.find(run_id) != std::string::npos;
  };
  EXPECT_TRUE(capture(false)) << "control: the run id is not in a capture without security";
  EXPECT_FALSE(capture(true)) << "the run id is on the wire in plaintext with security on";
}

}  // namespace
}  // namespace mtq::testing
