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
      for (const char* h : {"a", "l", "b", "c"}) Podman("rm -f -t 5 " + name_ + "-" + h);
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
  // The pods podman_play.py wrote to `dir` (pods.yaml, configmap.yaml) under
  // names of this run's own: the manifests name the pods, their volume
  // claims and the ConfigMap (mtq-replay-0, run-mtq-replay-0, mtq-config),
  // and podman_play.py takes no prefix, so two runs at once would share the
  // pods and volumes, and remove each other's. Each "mtq-" name becomes
  // name_ + "-" (mtq-replay-0 -> NAME-replay-0, run-mtq-learner-0 ->
  // run-NAME-learner-0), references too; the volumes' names are kept for
  // RemovePlayVolumes.
  void RenamePlayedPods(const std::string& dir) {
    const std::string script = dir + "/rename.py";
    WriteFile(script, R"(import sys, yaml
out, tag = sys.argv[1], sys.argv[2]
def rename(n):
    if not n.startswith(("mtq-", "run-mtq-")):
        sys.exit("rename.py: a name not of the manifests: %s" % n)
    return n.replace("mtq-", tag + "-", 1)
with open(out + "/configmap.yaml") as f:
    cm = yaml.safe_load(f)
cm["metadata"]["name"] = rename(cm["metadata"]["name"])
with open(out + "/pods.yaml") as f:
    docs = list(yaml.safe_load_all(f))
volumes = [cm["metadata"]["name"]]
for d in docs:
    d["metadata"]["name"] = rename(d["metadata"]["name"])
    if d["kind"] == "PersistentVolumeClaim":
        volumes.append(d["metadata"]["name"])
    for v in d.get("spec", {}).get("template", {}).get("spec", {}).get("volumes", []):
        if "persistentVolumeClaim" in v:
            v["persistentVolumeClaim"]["claimName"] = rename(v["persistentVolumeClaim"]["claimName"])
        if "configMap" in v:
            v["configMap"]["name"] = rename(v["configMap"]["name"])
    for labels in (d.get("spec", {}).get("selector", {}).get("matchLabels", {}),
                   d.get("spec", {}).get("template", {}).get("metadata", {}).get("labels", {})):
        pod = labels.get("statefulset.kubernetes.io/pod-name", "")
        if pod.startswith("mtq-"):  # the selector and the template may share one dict
            labels["statefulset.kubernetes.io/pod-name"] = rename(pod)
with open(out + "/configmap.yaml", "w") as f:
    yaml.safe_dump(cm, f, sort_keys=False)
with open(out + "/pods.yaml", "w") as f:
    yaml.safe_dump_all(docs, f, sort_keys=False)
print("\n".join(volumes))
)");
    const auto [rc, out] = RunCapture("python3 " + script + " " + dir + " " + name_ + " 2>&1");
    ASSERT_EQ(rc, 0) << out;
    play_volumes_.clear();
    for (size_t at = 0, end; at < out.size(); at = end + 1) {
      end = out.find('\n', at);
      if (end == std::string::npos) end = out.size();
      if (end > at) play_volumes_.push_back(out.substr(at, end - at));
    }
    ASSERT_GE(play_volumes_.size(), 3u) << out;  // the ConfigMap's, replay's and learner's claims
    const std::string pods = ReadFile(dir + "/pods.yaml") + ReadFile(dir + "/configmap.yaml");
    EXPECT_FALSE(std::regex_search(pods, std::regex("(name|claimName|pod-name): (run-)?mtq-")))
        << "a name of the manifests is left: " << pods;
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
  const std::string subnet = Subnet();
  std::smatch net;
  ASSERT_TRUE(
      std::regex_match(subnet, net, std::regex("([0-9]+\\.[0-9]+\\.[0-9]+)\\.0/(2[0-4]|1[0-9])")))
      << "not a /24 or wider: '" << subnet << "'";
  const std::string server = net[1].str() + ".10";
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
  ASSERT_NO_FATAL_FAILURE(RenamePlayedPods(out));
  played_ = out + "/pods.yaml";
  {
    const auto [rc, text] = Podman("kube play --network " + name_ + " --ip " + server +
                                   " --configmap " + out + "/configmap.yaml " + played_);
    ASSERT_EQ(rc, 0) << text;
  }
  const std::string replay = name_ + "-replay-0-pod-0-replay";  // pod NAME-replay-0-pod-0
  const std::string learner_pod = name_ + "-learner-0-pod-0";
  const auto status = [&] {
    return Podman("exec " + replay +
                  " /opt/mtqwale/deploy/container/entrypoint.sh status --wait-ms 3000")
        .second;
  };
  std::string json = WaitFor(
      [](const std::string& j) {
        return Counter(j, "replay", "actors") >= 2 && Counter(j, "learner", "update_step") >= 450 &&
               Counter(j, "discriminator", "updates") > 0;
      },
      150, status);
  ASSERT_EQ(CounterOf(json, "replay", "actors"), 2) << json << Podman("logs " + replay).second;
  ASSERT_GE(CounterOf(json, "learner", "update_step"), 450) << json;
  EXPECT_GT(CounterOf(json, "discriminator", "updates"), 0) << json;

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

}  // namespace
}  // namespace mtq::testing
