// The image (deploy/container) as a cluster of containers on one podman
// bridge network: each container one host of the layout
// (entry point `host NAME`: the launcher runs that host's processes), the
// learner alone in one with its run folder on a named volume. Needs podman and
// the image `mtqwale:latest` (the container_image test builds it); skipped
// without podman.
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>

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
    name_ = "mtq" + std::to_string(::getpid());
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
      for (const char* h : {"a", "l", "b", "c"}) Podman("rm -f -t 5 " + name_ + "-" + h);
      Podman("volume rm -f " + name_ + "-learner");
      Podman("network rm -f " + name_);
    }
    run_dir_.clear();  // nothing of the launcher on this machine
    ClusterTest::TearDown();
  }
  // The volumes `podman kube play` made: the claims and the ConfigMap's.
  void RemovePlayVolumes() {
    Podman("volume rm -f mtq-config");
    for (const char* v : {"replay", "learner", "actor"}) {
      for (const char* n : {"0", "1"}) Podman(std::string("volume rm -f run-mtq-") + v + "-" + n);
    }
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
};

TEST_F(ContainersTest, ContainersOnOneBridgeTrainAndTheLearnerResumesFromItsVolume) {
  WriteConfig("containers", 70, R"(cluster {
  process { role: "replay" host: "a" }
  process { role: "learner" host: "l" }
  process { role: "actor" id: 0 host: "b" }
  process { role: "actor" id: 1 host: "c" }
})" + TinyReachTraining("samples_per_insert: 1 error_buffer: 2000", 200));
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
  ASSERT_EQ(Counter(json, "replay", "actors"), 2) << json << Podman("logs " + name_ + "-a").second;
  ASSERT_GE(Counter(json, "learner", "update_step"), 450) << json;
  EXPECT_GE(Counter(json, "actor", "policy_version", 1), 3) << json;

  // The learner's container killed and started again: it resumes from the
  // checkpoint on its volume.
  ASSERT_EQ(Podman("kill " + name_ + "-l").first, 0);
  Podman("wait " + name_ + "-l");
  ASSERT_EQ(Podman("start " + name_ + "-l").first, 0);
  json = WaitFor([](const std::string& j) { return Counter(j, "learner", "resumed_from") > 0; }, 90,
                 [this] { return Status(); });
  EXPECT_GE(Counter(json, "learner", "resumed_from"), 400)
      << json << Podman("logs " + name_ + "-l").second;
  const int64_t version = Counter(json, "actor", "policy_version", 0);
  json = WaitFor(
      [&](const std::string& j) { return Counter(j, "actor", "policy_version", 0) > version; }, 60,
      [this] { return Status(); });
  EXPECT_GT(Counter(json, "actor", "policy_version", 0), version) << json;
}

// deploy/k8s/mtqwale.yaml through `podman kube play` (deploy/k8s/podman_play.py
// turns each StatefulSet replica into a Deployment of one with its own volume
// claim, which podman 4.3 can play), with a small run config in the
// ConfigMap: the pods find each other through the discovery server pod and
// train; the learner's pod killed and started again resumes from the
// checkpoint on its volume.
TEST_F(ContainersTest, KubePlayRunsTheManifestsThroughTheDiscoveryServer) {
  Podman("network rm -f " + name_);
  const int net = 20 + ::getpid() % 200;
  const std::string subnet = "10.89." + std::to_string(net) + ".0/24";
  const std::string server = "10.89." + std::to_string(net) + ".10";
  ASSERT_EQ(Podman("network create --subnet " + subnet + " " + name_).first, 0);
  WriteConfig(
      "kube", 71, TinyFourRoleCluster("samples_per_insert: 1 error_buffer: 2000", 200),
      "participant_profile: \"mtq_participant_udp\" insecure_network: true discovery { mode: "
      "SERVER servers: \"" +
          server + ":11811\" }");
  const std::string out = (dir_ / "play").string();
  {
    const auto [rc, text] =
        RunCapture("python3 " + kRoot + "/deploy/k8s/podman_play.py " + kRoot +
                   "/deploy/k8s/mtqwale.yaml " + server + " " + out + " " + config_ + " 2>&1");
    ASSERT_EQ(rc, 0) << text;
  }
  RemovePlayVolumes();  // a failed run's, which the pods would take up
  played_ = out + "/pods.yaml";
  {
    const auto [rc, text] = Podman("kube play --network " + name_ + " --ip " + server +
                                   " --configmap " + out + "/configmap.yaml " + played_);
    ASSERT_EQ(rc, 0) << text;
  }
  const auto status = [this] {
    return Podman(
               "exec mtq-replay-0-pod-0-replay "
               "/opt/mtqwale/deploy/container/entrypoint.sh status --wait-ms 3000")
        .second;
  };
  std::string json = WaitFor(
      [](const std::string& j) {
        return Counter(j, "replay", "actors") >= 2 && Counter(j, "learner", "update_step") >= 450 &&
               Counter(j, "discriminator", "updates") > 0;
      },
      150, status);
  ASSERT_EQ(Counter(json, "replay", "actors"), 2)
      << json << Podman("logs mtq-replay-0-pod-0-replay").second;
  ASSERT_GE(Counter(json, "learner", "update_step"), 450) << json;
  EXPECT_GT(Counter(json, "discriminator", "updates"), 0) << json;

  // The learner pod killed, then started again (podman 4.3 does not apply the
  // pod's restart policy to a killed container, as a kubelet would).
  ASSERT_EQ(Podman("pod kill mtq-learner-0-pod-0").first, 0);
  Podman("wait mtq-learner-0-pod-0-learner");
  ASSERT_EQ(Podman("pod start mtq-learner-0-pod-0").first, 0);
  json = WaitFor([](const std::string& j) { return Counter(j, "learner", "resumed_from") > 0; },
                 120, status);
  EXPECT_GE(Counter(json, "learner", "resumed_from"), 200)
      << json << Podman("ps -a --format '{{.Names}} {{.Status}}'").second;
}

}  // namespace
}  // namespace mtq::testing
