// The image (deploy/container) as a cluster of containers on one podman
// bridge network: each container one host of the layout
// (entry point `host NAME`: the launcher runs that host's processes), the
// learner alone in one with its run folder on a named volume. Needs podman and
// the image `mtqwale:latest` (the container_image test builds it); skipped
// without podman.
#include <unistd.h>

#include <chrono>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/common/cluster.h"

namespace mtq::testing {
namespace {

const std::string kImage = "mtqwale:latest";

class ContainersTest : public ClusterTest {
 protected:
  void SetUp() override {
    if (RunCapture("command -v podman >/dev/null").first != 0) GTEST_SKIP() << "needs podman";
    if (Podman("image exists " + kImage).first != 0) {
      GTEST_SKIP() << kImage << " not built (deploy/container/build.sh)";
    }
    // The network, containers and volume of this run's own name; podman
    // picks the network's subnet, free of every other network and
    // interface, under its own lock.
    name_ = UniqueName("mtq");
    const auto [rc, out] = Podman("network create " + name_);
    ASSERT_EQ(rc, 0) << out;
    made_ = true;
  }
  void TearDown() override {
    if (!played_.empty()) {
      Podman("kube down " + played_);
      RemovePlayVolumes();
    }
    if (made_) {
      for (const char* h :
           {"a", "l", "b", "c", "stranger-open", "stranger-foreign", "stranger-own"}) {
        Podman("rm -f -t 5 " + name_ + "-" + h);
      }
      Podman("volume rm -f " + name_ + "-learner");
      Podman("network rm -f " + name_);
    }
    run_dir_.clear();  // nothing of the launcher on this machine
    ClusterTest::TearDown();
  }
  // The network's IPv4 subnet as podman chose it ("10.89.3.0/24").
  std::string Subnet() {
    std::string s =
        Podman("network inspect " + name_ + " --format '{{range .Subnets}}{{.Subnet}} {{end}}'")
            .second;
    return s.substr(0, s.find_first_of(" \n"));
  }
  // Address .HOST of the network's subnet (a /24 or wider).
  std::string SubnetAddress(int host) {
    const std::string subnet = Subnet();
    std::smatch net;
    EXPECT_TRUE(
        std::regex_match(subnet, net, std::regex("([0-9]+\\.[0-9]+\\.[0-9]+)\\.0/(2[0-4]|1[0-9])")))
        << "not a /24 or wider: '" << subnet << "'";
    return net.empty() ? "" : net[1].str() + "." + std::to_string(host);
  }
  // deploy/k8s/MANIFEST converted by podman_play.py (FIRST_IP: the
  // discovery server's or the first pod's address; names prefixed with this
  // run's own, so that two runs at once share no pod or volume) and played
  // on the test's network with the small run config; `extra`: more flags.
  void Play(const std::string& manifest, const std::string& first_ip,
            const std::string& extra = "") {
    const std::string out = (dir_ / "play").string();
    {
      const auto [rc, text] = RunCapture(
          "python3 " + kRoot + "/deploy/k8s/podman_play.py " + kRoot + "/deploy/k8s/" + manifest +
          " " + first_ip + " " + out + " " + config_ + " --prefix " + name_ + extra + " 2>&1");
      ASSERT_EQ(rc, 0) << text;
    }
    play_volumes_.clear();
    const std::string volumes = ReadFile(out + "/volumes");
    for (size_t at = 0, end; at < volumes.size(); at = end + 1) {
      end = volumes.find('\n', at);
      if (end == std::string::npos) end = volumes.size();
      if (end > at) play_volumes_.push_back(volumes.substr(at, end - at));
    }
    ASSERT_GE(play_volumes_.size(), 3u) << volumes;  // the ConfigMap's, replay's, learner's
    const std::string pods = ReadFile(out + "/pods.yaml") + ReadFile(out + "/configmap.yaml");
    EXPECT_FALSE(std::regex_search(pods, std::regex("(name|claimName|pod-name): (run-)?mtq-")))
        << "a name of the manifests is left: " << pods;
    std::string args = ReadFile(out + "/play-args");
    args.erase(args.find_last_not_of("\n") + 1);
    played_ = out + "/pods.yaml";
    const auto [rc, text] = Podman("kube play --network " + name_ + " " + args + " " + played_);
    ASSERT_EQ(rc, 0) << text;
  }
  // Every process's status, read in the played replay pod (NAME-replay-0-pod-0).
  std::string PlayedStatus() {
    return Podman("exec " + name_ +
                  "-replay-0-pod-0-replay /opt/mtqwale/deploy/container/entrypoint.sh status "
                  "--wait-ms 3000")
        .second;
  }
  // Waits until the played pods train: both actors' transitions stored,
  // `updates` learner updates, the discriminator updating; the last status.
  std::string WaitUntilPlayedPodsTrain(int64_t updates, int seconds) {
    const std::string json = WaitFor(
        [&](const std::string& j) {
          return Counter(j, "replay", "actors") >= 2 &&
                 Counter(j, "learner", "update_step") >= updates &&
                 Counter(j, "discriminator", "updates") > 0;
        },
        seconds, [this] { return PlayedStatus(); });
    EXPECT_EQ(CounterOf(json, "replay", "actors"), 2)
        << json << Podman("logs " + name_ + "-replay-0-pod-0-replay").second;
    EXPECT_GE(CounterOf(json, "learner", "update_step"), updates) << json;
    EXPECT_GT(CounterOf(json, "discriminator", "updates"), 0) << json;
    return json;
  }
  // The volumes `podman kube play` made for this run: the claims and the ConfigMap's.
  void RemovePlayVolumes() {
    for (const std::string& v : play_volumes_) Podman("volume rm -f " + v);
  }
  std::pair<int, std::string> Podman(const std::string& args) {
    return RunCapture("CONTAINERS_CONF=" + kRoot + "/deploy/container/containers.conf podman " +
                      args + " 2>&1");
  }
  // Host `h` of the layout as a container on the test's network.
  void Run(const std::string& h, const std::string& volume = "") {
    const auto [rc, out] =
        Podman("run -d --name " + name_ + "-" + h + " --network " + name_ + " -v " + config_ +
               ":/etc/mtqwale/run.pbtxt:ro" + volume + " " + kImage + " host " + h);
    ASSERT_EQ(rc, 0) << out;
  }
  // Every process's status, read inside container a.
  std::string Status() {
    return Podman("exec " + name_ +
                  "-a /opt/mtqwale/deploy/container/entrypoint.sh status "
                  "--wait-ms 3000")
        .second;
  }
  std::string name_;
  std::string played_;  // the pods of `podman kube play`, taken down after
  bool made_ = false;
  std::vector<std::string> play_volumes_;  // the volumes of the played pods, by name
};

TEST_F(ContainersTest, ContainersOnOneBridgeTrainAndTheLearnerResumesFromItsVolume) {
  WriteConfig("containers", 70, R"(cluster {
  process { role: "replay" host: "a" }
  process { role: "learner" host: "l" }
  process { role: "actor" id: 0 host: "b" }
  process { role: "actor" id: 1 host: "c" }
})" + TinyReachTraining("samples_per_insert: 1 error_buffer: 2000", 200),
              // Hosts other than this one (the containers): a mode that
              // reaches them, opted into on the test's own network.
              "insecure_network: true discovery { mode: MULTICAST }");
  ::chmod(config_.c_str(), 0644);
  ::chmod(dir_.c_str(), 0755);  // the containers' user reads the config
  Run("a");
  Run("l", " -v " + name_ + "-learner:/var/lib/mtqwale/run");
  Run("b");
  Run("c");
  std::string json = WaitFor(
      [](const std::string& j) {
        return Counter(j, "replay", "actors") >= 2 &&
               Counter(j, "actor", "policy_version", 0) >= 3 &&
               Counter(j, "actor", "policy_version", 1) >= 3 &&
               Counter(j, "learner", "update_step") >= 450;
      },
      120, [this] { return Status(); });
  ASSERT_EQ(CounterOf(json, "replay", "actors"), 2)
      << json << Podman("logs " + name_ + "-a").second;
  ASSERT_GE(CounterOf(json, "learner", "update_step"), 450) << json;
  EXPECT_GE(CounterOf(json, "actor", "policy_version", 1), 3) << json;

  // The learner's container killed and started again: it resumes from the
  // checkpoint on its volume.
  ASSERT_EQ(Podman("kill " + name_ + "-l").first, 0);
  Podman("wait " + name_ + "-l");
  ASSERT_EQ(Podman("start " + name_ + "-l").first, 0);
  json = WaitFor([](const std::string& j) { return Counter(j, "learner", "resumed_from") > 0; }, 90,
                 [this] { return Status(); });
  EXPECT_GE(CounterOf(json, "learner", "resumed_from"), 400)
      << json << Podman("logs " + name_ + "-l").second;
  const int64_t version = CounterOf(json, "actor", "policy_version", 0);
  json = WaitFor(
      [&](const std::string& j) { return Counter(j, "actor", "policy_version", 0) > version; }, 60,
      [this] { return Status(); });
  EXPECT_GT(CounterOf(json, "actor", "policy_version", 0), version) << json;
}

// deploy/k8s/mtqwale.yaml through `podman kube play` (deploy/k8s/podman_play.py
// turns each StatefulSet replica into a Deployment of one with its own volume
// claim, which podman 4.3 can play), with a small run config in the
// ConfigMap: the pods find each other through the discovery server pod and
// train; the learner's pod killed and started again resumes from the
// checkpoint on its volume.
TEST_F(ContainersTest, KubePlayRunsTheManifestsThroughTheDiscoveryServer) {
  // The discovery server's address: .10 of the subnet podman gave the
  // test's network (a fixed one could be another network's).
  const std::string server = SubnetAddress(10);
  ASSERT_FALSE(server.empty());
  WriteConfig(
      "kube", 71, TinyFourRoleCluster("samples_per_insert: 1 error_buffer: 2000", 200),
      "participant_profile: \"mtq_participant_udp\" insecure_network: true discovery { mode: "
      "SERVER servers: \"" +
          server + ":11811\" }");
  ASSERT_NO_FATAL_FAILURE(Play("mtqwale.yaml", server));
  const std::string learner_pod = name_ + "-learner-0-pod-0";
  const auto status = [this] { return PlayedStatus(); };
  std::string json = WaitUntilPlayedPodsTrain(450, 150);
  ASSERT_FALSE(HasFailure());

  // The learner pod killed, then started again (podman 4.3 does not apply the
  // pod's restart policy to a killed container, as a kubelet would).
  ASSERT_EQ(Podman("pod kill " + learner_pod).first, 0);
  Podman("wait " + learner_pod + "-learner");
  ASSERT_EQ(Podman("pod start " + learner_pod).first, 0);
  json = WaitFor([](const std::string& j) { return Counter(j, "learner", "resumed_from") > 0; },
                 120, status);
  EXPECT_GE(CounterOf(json, "learner", "resumed_from"), 200)
      << json << Podman("ps -a --format '{{.Names}} {{.Status}}'").second;
}

// deploy/k8s/mtqwale-secured.yaml through `podman kube play`: DDS Security on,
// the certificates from the Secrets of `launch/mtq security secrets` (played
// as ConfigMaps), discovery unicast to the headless Services' names (each pod's
// /etc/hosts): the pods train. Then strangers on the same network, with the
// same peers and the same run config but for the certificates, each run as an
// actor for the same time: with no security, and with an actor certificate
// of a foreign CA, they are not stored; with a certificate of the run's own
// CA (the control), it is.
TEST_F(ContainersTest, KubePlaySecuredManifestsTrainAndStrangersAreNotStored) {
  const std::string first = SubnetAddress(20);
  ASSERT_FALSE(first.empty());
  const std::string peers =
      "discovery { mode: PEERS peers: \"127.0.0.1\" peers: \"mtq-replay\" peers: "
      "\"mtq-learner\" peers: \"mtq-discriminator\" peers: \"mtq-actor\" }";
  const std::string tiny = TinyFourRoleCluster("samples_per_insert: 1 error_buffer: 2000", 200);
  WriteConfig("kube-sec", 72, tiny,
              "participant_profile: \"mtq_participant_udp\" security { enabled: true dir: "
              "\"/tmp/mtq-security\" } " +
                  peers);
  const std::string sec = (dir_ / "sec").string(), foreign = (dir_ / "foreign").string();
  const auto mtq = [&](const std::string& args) {
    return RunCapture("MTQ_BIN=" + BinDir() + " " + kRoot + "/launch/mtq " + args + " 2>&1");
  };
  ASSERT_EQ(
      mtq("security init " + sec + " actor:0 actor:1 replay:0 learner:0 discriminator:0").first, 0);
  ASSERT_EQ(mtq("security init " + foreign + " actor:7").first, 0);
  const std::string secrets = (dir_ / "secrets.yaml").string();
  ASSERT_EQ(mtq("security secrets " + sec + " > " + secrets).first, 0);
  ASSERT_NO_FATAL_FAILURE(Play("mtqwale-secured.yaml", first, " --secrets " + secrets));
  const auto status = [this] { return PlayedStatus(); };
  WaitUntilPlayedPodsTrain(200, 180);
  ASSERT_FALSE(HasFailure());
  // Each pod's probe sees its own process (an actor pod's through
  // 127.0.0.1: no Service is only its own).
  for (const std::string container :
       {"actor-0-0-pod-0-actor", "replay-0-pod-0-replay", "discriminator-pod-0-discriminator"}) {
    const std::string role = container.substr(container.rfind('-') + 1);
    const auto [rc, out] = Podman("exec " + name_ + "-" + container +
                                  " /opt/mtqwale/deploy/container/entrypoint.sh probe " + role);
    EXPECT_EQ(rc, 0) << container << "'s probe: " << out;
  }

  // The stranger: actor 7 on the test's network, the Services' names in its
  // /etc/hosts as in the played pods', the run config and, if any, its
  // certificate's folder mounted (readable by the image's user).
  std::string hosts;
  {
    const std::string pods = ReadFile((dir_ / "play" / "pods.yaml").string());
    std::smatch m;
    for (const char* service : {"mtq-replay", "mtq-learner", "mtq-discriminator"}) {
      ASSERT_TRUE(std::regex_search(
          pods, m, std::regex("- ip: ([0-9.]+)\\s+hostnames:\\s+- " + std::string(service))))
          << pods;
      hosts += " --add-host " + std::string(service) + ":" + m[1].str();
    }
  }
  const auto stranger = [&](const std::string& tag, const std::string& security_dir) {
    const std::string cfg = (dir_ / ("stranger-" + tag + ".pbtxt")).string();
    WriteFile(cfg,
              "run_id: \"kube-sec\"\ndds { domain_id: " + std::to_string(domain_) +
                  " participant_profile: \"mtq_participant_udp\" " +
                  (security_dir.empty() ? "insecure_network: true "
                                        : "security { enabled: true dir: \"/etc/mtqwale/sec\" } ") +
                  peers + " }\n" + tiny);
    ::chmod(cfg.c_str(), 0644);
    std::string mounts = " -v " + cfg + ":/etc/mtqwale/run.pbtxt:ro";
    if (!security_dir.empty()) {
      RunCapture("chmod -R a+rX " + security_dir);
      mounts += " -v " + security_dir + ":/etc/mtqwale/sec:ro";
    }
    const std::string name = name_ + "-stranger-" + tag;
    const auto [rc, out] = Podman("run -d --name " + name + " --network " + name_ + hosts + mounts +
                                  " -e MTQ_ID=7 " + kImage + " actor");
    EXPECT_EQ(rc, 0) << out;
    return name;
  };
  ::chmod(dir_.c_str(), 0755);
  const auto actors_after = [&](const std::string& name, int want, int seconds) {
    const std::string j =
        WaitFor([&](const std::string& s) { return Counter(s, "replay", "actors") >= want; },
                seconds, status);
    const std::string logs = Podman("logs " + name).second;
    // Refused, not gone: the stranger's actor ran the whole window.
    EXPECT_NE(Podman("inspect -f '{{.State.Running}}' " + name).second.find("true"),
              std::string::npos)
        << "the stranger " << name << " was not running: " << logs;
    Podman("rm -f -t 2 " + name);
    return std::make_pair(CounterOf(j, "replay", "actors"), logs + j);
  };
  {
    const auto [actors, why] = actors_after(stranger("open", ""), 3, 40);
    EXPECT_EQ(actors, 2) << "a stranger without security was stored: " << why;
  }
  {
    const auto [actors, why] = actors_after(stranger("foreign", foreign), 3, 40);
    EXPECT_EQ(actors, 2) << "a foreign CA's actor was stored: " << why;
  }
  ASSERT_EQ(mtq("security issue " + sec + " actor:7").first, 0);
  {
    const auto [actors, why] = actors_after(stranger("own", sec), 3, 60);
    EXPECT_EQ(actors, 3) << "control: the run's own CA's actor 7 was not stored: " << why;
  }
}

}  // namespace
}  // namespace mtq::testing
