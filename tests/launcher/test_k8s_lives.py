"""deploy/k8s/lives-job.yaml: single lives as an Indexed Job (shard i of
completions per pod, a shared run folder, retries), its run config the
hard-life benchmark's, the image's `lives` entry point, and the Job as
podman plays it (one pod per index)."""
import importlib.util
import json
import os
import shutil
import subprocess

import pytest
import yaml

from conftest import REPO, wait_until

MANIFEST = os.path.join(REPO, "deploy", "k8s", "lives-job.yaml")
ENTRY = os.path.join(REPO, "deploy", "container", "entrypoint.sh")


def docs():
    with open(MANIFEST) as f:
        return {(d["kind"], d["metadata"]["name"]): d for d in yaml.safe_load_all(f)}


def test_an_indexed_job_of_shards_on_a_shared_run_folder():
    job = docs()[("Job", "mtq-lives")]
    spec = job["spec"]
    assert spec["completionMode"] == "Indexed"
    assert 1 <= spec["parallelism"] <= spec["completions"]
    assert spec["backoffLimit"] >= spec["completions"]  # every shard may be retried
    pod = spec["template"]["spec"]
    assert pod["restartPolicy"] == "OnFailure"
    (c,) = pod["containers"]
    env = {e["name"]: e["value"] for e in c["env"]}
    assert env["MTQ_SHARDS"] == str(spec["completions"])  # shard i of completions
    assert c["args"][0] == "lives"
    lives = c["args"][c["args"].index("--lives") + 1]
    assert lives.startswith("/opt/mtqwale/")
    assert os.path.exists(os.path.join(REPO, lives[len("/opt/mtqwale/"):]))
    mounts = {m["name"]: m["mountPath"] for m in c["volumeMounts"]}
    assert mounts == {"config": "/etc/mtqwale", "run": "/var/lib/mtqwale/run"}
    vols = {v["name"]: v for v in pod["volumes"]}
    claim = vols["run"]["persistentVolumeClaim"]["claimName"]
    assert docs()[("PersistentVolumeClaim", claim)]["spec"]["accessModes"] == ["ReadWriteMany"]
    assert vols["config"]["configMap"]["name"] == "mtq-lives-config"


def config_json(path):
    binary = os.path.join(REPO, "build", "bin", "mtq-config")
    assert os.path.exists(binary), "build first: %s is missing" % binary
    p = subprocess.run([binary, "--config", str(path), "json"], capture_output=True, text=True,
                       env=dict(os.environ, MTQ_ROOT=REPO))
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def test_the_job_runs_the_hard_life_benchmarks_config(tmp_path):
    path = tmp_path / "run.pbtxt"
    path.write_text(docs()[("ConfigMap", "mtq-lives-config")]["data"]["run.pbtxt"])
    mine = config_json(path)
    shipped = config_json(os.path.join(REPO, "deploy", "configs", "hard_lives.pbtxt"))
    assert mine == shipped
    assert mine["single_life"]["max_steps"] in (100000, "100000")


def entrypoint(tmp_path, env):
    stub = tmp_path / "bin"
    stub.mkdir(exist_ok=True)
    (stub / "mtq-single-life").write_text('#!/bin/sh\necho "$@"\n')
    os.chmod(stub / "mtq-single-life", 0o755)
    e = dict(os.environ, PATH="%s:%s" % (stub, os.environ["PATH"]),
             MTQ_RUN_DIR=str(tmp_path / "run"), MTQ_CONFIG="/etc/c.pbtxt", **env)
    return subprocess.run(["sh", ENTRY, "lives", "--lives", "H"], capture_output=True,
                          text=True, env=e)


def test_the_lives_entry_point_runs_the_pods_shard(tmp_path):
    p = entrypoint(tmp_path, {"JOB_COMPLETION_INDEX": "2", "MTQ_SHARDS": "8"})
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == ["--config", "/etc/c.pbtxt", "--run-dir", str(tmp_path / "run"),
                                "--shard", "2/8", "--id", "2", "--lives", "H"]
    p = entrypoint(tmp_path, {"MTQ_SHARDS": "8"})  # not a Job's pod: refused
    assert p.returncode != 0 and "JOB_COMPLETION_INDEX" in p.stderr


def test_podman_play_makes_one_pod_per_index():
    spec = importlib.util.spec_from_file_location(
        "podman_play", os.path.join(REPO, "deploy", "k8s", "podman_play.py"))
    play = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(play)
    out = play.indexed_job(MANIFEST)
    pods = [d for d in out if d["kind"] == "Pod"]
    assert [p["metadata"]["name"] for p in pods] == ["mtq-lives-%d" % i for i in range(8)]
    for i, p in enumerate(pods):
        (c,) = p["spec"]["containers"]
        assert {"name": "JOB_COMPLETION_INDEX", "value": str(i)} in c["env"]
        assert p["spec"]["restartPolicy"] == "OnFailure"
    kinds = sorted(d["kind"] for d in out if d["kind"] != "Pod")
    assert kinds == ["ConfigMap", "PersistentVolumeClaim"]
    two = [d for d in play.indexed_job(MANIFEST, [0, 5]) if d["kind"] == "Pod"]
    assert [p["metadata"]["name"] for p in two] == ["mtq-lives-0", "mtq-lives-5"]


def podman(*args, check=False):
    env = dict(os.environ, CONTAINERS_CONF=os.path.join(REPO, "deploy", "container",
                                                        "containers.conf"))
    return subprocess.run(["podman"] + list(args), capture_output=True, text=True, env=env,
                          check=check)


def test_two_shards_of_the_indexed_job_through_podman_kube_play(tmp_path):
    """The Job as podman plays it (one pod per index, the shared claim a
    volume): two shards of six goal-hidden frozen lives; shard 1's container
    killed mid-shard and its pod started again (podman 4.3 does not restart a
    killed container as a kubelet would) resumes it; every life's row once."""
    if shutil.which("podman") is None:
        pytest.skip("needs podman (.ci/run installs it)")
    if podman("image", "exists", "mtqwale:latest").returncode != 0:
        pytest.fail("mtqwale:latest is not built (deploy/container/build.sh; ctest's "
                    "container_image test builds it before pytest runs)")
    spec = importlib.util.spec_from_file_location(
        "podman_play", os.path.join(REPO, "deploy", "k8s", "podman_play.py"))
    play = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(play)
    docs_ = play.indexed_job(MANIFEST, [0, 1])
    tag = "mtq%d" % os.getpid()  # names of this run's own
    pods, configmap = [], None
    for d in docs_:
        if d["kind"] == "ConfigMap":
            d["metadata"]["name"] = tag + "-config"
            configmap = d
            continue
        if d["kind"] == "PersistentVolumeClaim":
            d["metadata"]["name"] = tag + "-run"
        if d["kind"] == "Pod":
            d["metadata"]["name"] = d["metadata"]["name"].replace("mtq-lives", tag)
            (c,) = d["spec"]["containers"]
            c["env"] = [e for e in c["env"] if e["name"] != "MTQ_SHARDS"] + [
                {"name": "MTQ_SHARDS", "value": "2"}]
            c["args"] = ["lives", "--tasks", "push,drawer-open,window-close", "--trials", "2",
                         "--max-steps", "30000", "--methods", "mt-sac-frozen", "--masking", "on"]
            for v in d["spec"]["volumes"]:
                if "persistentVolumeClaim" in v:
                    v["persistentVolumeClaim"]["claimName"] = tag + "-run"
                if "configMap" in v:
                    v["configMap"]["name"] = tag + "-config"
        pods.append(d)
    (tmp_path / "cm.yaml").write_text(yaml.safe_dump(configmap))
    played = tmp_path / "job.yaml"
    played.write_text(yaml.safe_dump_all(pods))
    try:
        p = podman("kube", "play", "--configmap", str(tmp_path / "cm.yaml"), str(played))
        assert p.returncode == 0, p.stdout + p.stderr
        mount = podman("volume", "inspect", tag + "-run", "--format", "{{.Mountpoint}}",
                       check=True).stdout.strip()
        results = os.path.join(mount, "results")

        def rows():
            out = []
            for name in ("lives-0-of-2.jsonl", "lives-1-of-2.jsonl"):
                path = os.path.join(results, name)
                if os.path.exists(path):
                    with open(path) as f:
                        out += [json.loads(l) for l in f if l.endswith("\n")]
            return out

        def shard1():
            return [r for r in rows() if (r["task"], r["seed"]) in
                    {("drawer-open", 100000), ("push", 100001), ("window-close", 100001)}]
        assert wait_until(lambda: len(shard1()) >= 1, 180, 0.5), podman("logs", tag + "-1-lives").stdout
        podman("kill", tag + "-1-lives")
        podman("wait", tag + "-1-lives")
        assert len(shard1()) < 3, "shard 1 ended before it was killed: no resume to test"
        assert podman("pod", "start", tag + "-1").returncode == 0
        assert wait_until(lambda: len(rows()) >= 6, 240, 0.5), podman("logs", tag + "-1-lives").stdout
        for c in (tag + "-0-lives", tag + "-1-lives"):
            podman("wait", c)
        keys = sorted((r["task"], r["seed"]) for r in rows())
        assert keys == sorted((t, 100000 + i) for t in ("push", "drawer-open", "window-close")
                              for i in range(2))
        assert "already in" in podman("logs", tag + "-1-lives").stdout
    finally:
        podman("kube", "down", str(played))
        podman("volume", "rm", "-f", tag + "-run")
        podman("volume", "rm", "-f", tag + "-config")
