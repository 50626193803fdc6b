"""deploy/k8s/mtqwale.yaml: every role is there with the image's entry point
for it, the actors scale by replicas with ids from their ordinals, the
stateful roles keep their run folders on volumes, the probes ask mtq/status,
and the ConfigMap's run config passes mtq-config's check."""
import os
import subprocess
import sys

import pytest
import yaml

from conftest import REPO

MANIFEST = os.path.join(REPO, "deploy", "k8s", "mtqwale.yaml")
ENTRY = "/opt/mtqwale/deploy/container/entrypoint.sh"


def docs():
    with open(MANIFEST) as f:
        return {(d["kind"], d["metadata"]["name"]): d for d in yaml.safe_load_all(f)}


def container(d):
    spec = d["spec"]["template"]["spec"] if "template" in d["spec"] else d["spec"]
    (c,) = spec["containers"]
    return c, spec


def test_every_role_has_its_workload():
    kinds = docs()
    want = {("Deployment", "mtq-discovery"), ("Service", "mtq-discovery"),
            ("StatefulSet", "mtq-replay"), ("StatefulSet", "mtq-learner"),
            ("Deployment", "mtq-discriminator"), ("StatefulSet", "mtq-actor"),
            ("Job", "mtq-export-prior"), ("ConfigMap", "mtq-config"),
            ("NetworkPolicy", "mtq-only-the-run")}
    assert set(kinds) == want
    for (kind, name), d in kinds.items():
        if kind in ("Deployment", "StatefulSet"):
            c, _ = container(d)
            assert c["args"][0] == name[len("mtq-"):]  # the entry point of its role


def workloads(kinds):
    return {k: d for k, d in kinds.items() if k[0] in ("Deployment", "StatefulSet", "Job")}


@pytest.mark.parametrize("secured", [False, True])
def test_every_pod_is_hardened_and_only_the_runs_pods_reach_it(secured):
    kinds = secured_docs() if secured else docs()
    for (kind, name), d in workloads(kinds).items():
        c, spec = container(d)
        pod = spec["securityContext"]
        assert pod["runAsNonRoot"] is True and pod["runAsUser"] == 10001, name
        assert pod["seccompProfile"] == {"type": "RuntimeDefault"}, name
        assert c["securityContext"] == {"allowPrivilegeEscalation": False,
                                        "readOnlyRootFilesystem": True,
                                        "capabilities": {"drop": ["ALL"]}}, name
        if name != "mtq-discovery":  # the root is read-only: what the entry point writes
            assert {"name": "tmp", "mountPath": "/tmp"} in c["volumeMounts"], name
            assert {"name": "tmp", "emptyDir": {}} in spec["volumes"], name
        if kind != "Job" and name not in ("mtq-discovery", "mtq-export-prior"):
            assert {"name": "run", "mountPath": "/var/lib/mtqwale/run"} in c["volumeMounts"], name
        labels = d["spec"]["template"]["metadata"]["labels"]
        assert labels["app.kubernetes.io/part-of"] == "mtqwale", name  # the policy covers it
    policy = kinds[("NetworkPolicy", "mtq-only-the-run")]["spec"]
    run = {"podSelector": {"matchLabels": {"app.kubernetes.io/part-of": "mtqwale"}}}
    assert policy["podSelector"] == run["podSelector"]
    assert policy["policyTypes"] == ["Ingress", "Egress"]
    assert policy["ingress"] == [{"from": [run]}]
    assert policy["egress"][0] == {"to": [run]}
    assert all(p["port"] == 53 for p in policy["egress"][1]["ports"])  # DNS, nothing else


def test_actors_scale_by_replicas_with_ids_from_ordinals_and_keep_their_logs():
    actor = docs()[("StatefulSet", "mtq-actor")]
    c, spec = container(actor)
    assert {"name": "MTQ_ID_FROM_HOSTNAME", "value": "1"} in c["env"]
    assert actor["spec"]["replicas"] >= 1
    assert [t["metadata"]["name"] for t in actor["spec"]["volumeClaimTemplates"]] == ["run"]
    assert {"name": "run", "mountPath": "/var/lib/mtqwale/run"} in c["volumeMounts"]
    assert spec["terminationGracePeriodSeconds"] >= 15  # the drain after SIGTERM


@pytest.mark.parametrize("role", ["replay", "learner"])
def test_stateful_roles_keep_their_run_folder_on_a_volume(role):
    d = docs()[("StatefulSet", "mtq-" + role)]
    c, _ = container(d)
    assert {"name": "run", "mountPath": "/var/lib/mtqwale/run"} in c["volumeMounts"]
    assert d["spec"]["replicas"] == 1


@pytest.mark.parametrize("role", ["replay", "learner", "actor", "discriminator"])
def test_probes_ask_mtq_status_for_the_role(role):
    kinds = docs()
    d = kinds.get(("StatefulSet", "mtq-" + role)) or kinds[("Deployment", "mtq-" + role)]
    c, _ = container(d)
    assert c["readinessProbe"]["exec"]["command"] == [ENTRY, "probe", role]
    if "livenessProbe" in c:
        assert c["livenessProbe"]["exec"]["command"] == [ENTRY, "probe", role]
    assert "requests" in c["resources"]


def test_the_config_map_holds_a_valid_run_config_with_a_discovery_server(tmp_path):
    cfg = docs()[("ConfigMap", "mtq-config")]["data"]["run.pbtxt"]
    assert 'mode: SERVER servers: "mtq-discovery:11811"' in cfg
    binary = os.path.join(REPO, "build", "bin", "mtq-config")
    if not os.path.exists(binary):
        pytest.skip("needs the build")
    path = tmp_path / "run.pbtxt"
    path.write_text(cfg)
    p = subprocess.run([binary, "--config", str(path), "check"], capture_output=True, text=True,
                       env=dict(os.environ, MTQ_ROOT=REPO))
    assert p.returncode == 0, p.stderr


def test_podman_play_turns_each_statefulset_replica_into_a_deployment(tmp_path):
    import importlib.util
    spec = importlib.util.spec_from_file_location(
        "podman_play", os.path.join(REPO, "deploy", "k8s", "podman_play.py"))
    play = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(play)
    (configmap,), pods, ips = play.convert(MANIFEST, "10.89.5.10")
    assert ips == ["10.89.5.10"]
    assert '"10.89.5.10:11811"' in configmap["data"]["run.pbtxt"]
    assert pods[0]["metadata"]["name"] == "mtq-discovery"  # first: it takes --ip
    kinds = [(d["kind"], d["metadata"]["name"]) for d in pods]
    assert ("Deployment", "mtq-actor-1") in kinds and ("Deployment", "mtq-actor-2") not in kinds
    assert ("PersistentVolumeClaim", "run-mtq-learner-0") in kinds
    assert not [k for k in kinds if k[0] in ("StatefulSet", "Service", "Job")]
    actor1 = next(d for d in pods if d["metadata"]["name"] == "mtq-actor-1")
    c, spec_ = container(actor1)
    assert {"name": "MTQ_ID", "value": "1"} in c["env"]
    assert not [e for e in c["env"] if e["name"] == "MTQ_ID_FROM_HOSTNAME"]
    assert {"name": "run", "persistentVolumeClaim": {"claimName": "run-mtq-actor-1"}} in \
        spec_["volumes"]
    own = tmp_path / "run.pbtxt"
    own.write_text('run_id: "x"\n')
    (configmap,), _, _ = play.convert(MANIFEST, "10.89.5.10", str(own))
    assert configmap["data"]["run.pbtxt"] == 'run_id: "x"\n'
    # --prefix: every name of the manifests (pods, claims, ConfigMaps) renamed.
    (configmap,), pods, _ = play.convert(MANIFEST, "10.89.5.10", prefix="t1")
    names = [configmap["metadata"]["name"]] + [d["metadata"]["name"] for d in pods]
    assert "t1-config" in names and "run-t1-learner-0" in names and "t1-actor-1" in names
    assert not [n for n in names if "mtq-" in n], names
    assert "mtq-" not in yaml.safe_dump_all(pods)


SECURED = os.path.join(REPO, "deploy", "k8s", "mtqwale-secured.yaml")


def load_module(name, path):
    import importlib.util
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_secured_manifest_is_made_from_the_manifest_by_secure_py():
    p = subprocess.run([sys.executable, os.path.join(REPO, "deploy", "k8s", "secure.py"), MANIFEST],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    with open(SECURED) as f:
        assert f.read() == p.stdout, "deploy/k8s/mtqwale-secured.yaml is stale: run secure.py"


def secured_docs():
    with open(SECURED) as f:
        return {(d["kind"], d["metadata"]["name"]): d for d in yaml.safe_load_all(f)}


def test_the_secured_manifest_mounts_each_pod_its_own_identity_and_peers_by_service_names():
    kinds = secured_docs()
    assert ("Deployment", "mtq-discovery") not in kinds  # SERVER discovery cannot be secured
    cfg = kinds[("ConfigMap", "mtq-config")]["data"]["run.pbtxt"]
    assert 'security { enabled: true dir: "/tmp/mtq-security" }' in cfg
    assert "insecure_network" not in cfg and "SERVER" not in cfg and '"discovery"' not in cfg
    services = ["mtq-replay", "mtq-learner", "mtq-discriminator", "mtq-actor"]
    # Every workload's Service (a pod that moves reaches all the others), and
    # the pod itself (its probes).
    assert "mode: PEERS " + " ".join('peers: "%s"' % p for p in ["127.0.0.1"] + services) in cfg
    for name in services:  # headless, listed before ready (readiness needs discovery)
        spec = kinds[("Service", name)]["spec"]
        assert spec["clusterIP"] == "None" and spec["publishNotReadyAddresses"] is True
        assert spec["selector"] == {"app.kubernetes.io/component": name[len("mtq-"):]}
    identity = {"mtq-replay": "mtq-identity-replay-0", "mtq-learner": "mtq-identity-learner-0",
                "mtq-discriminator": "mtq-identity-discriminator-0",
                "mtq-actor-0": "mtq-identity-actor-0", "mtq-actor-1": "mtq-identity-actor-1",
                "mtq-export-prior": "mtq-identity-operator"}
    assert set(workloads(kinds)) == {("StatefulSet", n) for n in (
        "mtq-replay", "mtq-learner", "mtq-actor-0", "mtq-actor-1")} | {
        ("Deployment", "mtq-discriminator"), ("Job", "mtq-export-prior")}
    for (kind, name), d in workloads(kinds).items():
        c, spec = container(d)
        secrets = {v["secret"]["secretName"] for v in spec["volumes"] if "secret" in v}
        # Its own identity and the probes' (status only): never the monitor's
        # (every topic) nor another actor's.
        want = {"mtq-security", identity[name]} | (
            set() if kind == "Job" else {"mtq-identity-probe"})
        assert secrets == want, name
        for s in secrets:
            volume = s[len("mtq-"):]
            assert {"name": volume, "mountPath": "/etc/mtqwale/secrets/" + volume,
                    "readOnly": True} in c["volumeMounts"]
        assert spec["securityContext"]["fsGroup"] == 10001  # the image's user reads the keys
    # Everything else as in mtqwale.yaml; actor I of its own StatefulSet is actor I.
    for key, d in docs().items():
        if key[1] not in ("mtq-discovery", "mtq-actor") and key[0] in ("StatefulSet", "Deployment"):
            c, _ = container(d)
            c2, _ = container(kinds[key])
            assert c2["args"] == c["args"] and c2["env"] == c["env"]
    plain, _ = container(docs()[("StatefulSet", "mtq-actor")])
    for i in (0, 1):
        d = kinds[("StatefulSet", "mtq-actor-%d" % i)]
        c, _ = container(d)
        assert d["spec"]["replicas"] == 1 and c["args"] == plain["args"]
        assert c["env"] == [{"name": "MTQ_ID", "value": str(i)}]
        assert d["spec"]["selector"]["matchLabels"]["mtqwale/actor"] == str(i)


def test_the_secured_config_map_holds_a_valid_run_config(tmp_path):
    binary = os.path.join(REPO, "build", "bin", "mtq-config")
    if not os.path.exists(binary):
        pytest.skip("needs the build")
    path = tmp_path / "run.pbtxt"
    path.write_text(secured_docs()[("ConfigMap", "mtq-config")]["data"]["run.pbtxt"])
    p = subprocess.run([binary, "--config", str(path), "check"], capture_output=True, text=True,
                       env=dict(os.environ, MTQ_ROOT=REPO))
    assert p.returncode == 0, p.stderr


def test_podman_play_gives_the_secured_pods_addresses_service_names_and_secrets(tmp_path):
    play = load_module("podman_play", os.path.join(REPO, "deploy", "k8s", "podman_play.py"))
    secret = {"apiVersion": "v1", "kind": "Secret", "metadata": {"name": "mtq-identity-actor-0"},
              "data": {"actor-0.key.pem": "a2V5Cg=="}}
    configmaps, pods, ips = play.convert(SECURED, "10.89.5.20", secrets=[secret])
    workloads = [d for d in pods if d["kind"] == "Deployment"]
    assert ips == ["10.89.5.%d" % (20 + i) for i in range(len(workloads))]
    by_ip = dict(zip(ips, (d["metadata"]["name"] for d in workloads)))
    for d in workloads:
        aliases = sorted((a["hostnames"][0], by_ip[a["ip"]])
                         for a in d["spec"]["template"]["spec"]["hostAliases"])
        assert aliases == [("mtq-actor", "mtq-actor-0-0"), ("mtq-actor", "mtq-actor-1-0"),
                           ("mtq-discriminator", "mtq-discriminator"),
                           ("mtq-learner", "mtq-learner-0"), ("mtq-replay", "mtq-replay-0")]
        volumes = d["spec"]["template"]["spec"]["volumes"]
        assert not [v for v in volumes if "secret" in v]  # podman 4.3 crashes on them
        assert {"name": "security", "configMap": {"name": "mtq-security"}} in volumes
    assert configmaps[1] == {"apiVersion": "v1", "kind": "ConfigMap",
                             "metadata": {"name": "mtq-identity-actor-0"},
                             "data": {"actor-0.key.pem": "key\n"}}
