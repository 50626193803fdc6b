#!/usr/bin/env python3
"""The Kubernetes manifests as podman 4.3 can play them (`podman kube play`
knows Pods, Deployments, PersistentVolumeClaims and ConfigMaps, not
StatefulSets, Services or Jobs):

  deploy/k8s/podman_play.py deploy/k8s/mtqwale.yaml DISCOVERY_IP OUT_DIR [RUN_CONFIG]

writes OUT_DIR/configmap.yaml (the run config, or RUN_CONFIG's text, its
discovery server at DISCOVERY_IP, where no Service name resolves) and
OUT_DIR/pods.yaml: each
StatefulSet replica as a Deployment of one whose MTQ_ID is the ordinal and
whose volume claim is a PersistentVolumeClaim of its own (a podman volume),
the discovery server's Deployment first (give it DISCOVERY_IP with
`podman kube play --ip`). Services and Jobs are left out.

  deploy/k8s/podman_play.py --job deploy/k8s/lives-job.yaml OUT_DIR [I,J,...]

writes OUT_DIR/job.yaml: an Indexed Job as one Pod per completion index
(all, or the listed ones) with JOB_COMPLETION_INDEX set, its ConfigMap and
claim beside them.
"""
import copy
import os
import sys

import yaml


def replicas_of(statefulset):
    """One Deployment and its claims per replica of a StatefulSet."""
    name = statefulset["metadata"]["name"]
    out = []
    for ordinal in range(statefulset["spec"].get("replicas", 1)):
        pod = "%s-%d" % (name, ordinal)
        template = copy.deepcopy(statefulset["spec"]["template"])
        spec = template["spec"]
        (container,) = spec["containers"]
        env = [e for e in container.get("env", []) if e["name"] not in ("MTQ_ID",
                                                                      "MTQ_ID_FROM_HOSTNAME")]
        container["env"] = env + [{"name": "MTQ_ID", "value": str(ordinal)}]
        for claim in statefulset["spec"].get("volumeClaimTemplates", []):
            claim_name = "%s-%s" % (claim["metadata"]["name"], pod)
            out.append({"apiVersion": "v1", "kind": "PersistentVolumeClaim",
                        "metadata": {"name": claim_name}, "spec": claim["spec"]})
            spec.setdefault("volumes", []).append(
                {"name": claim["metadata"]["name"],
                 "persistentVolumeClaim": {"claimName": claim_name}})
        labels = dict(template["metadata"]["labels"], **{"statefulset.kubernetes.io/pod-name": pod})
        template["metadata"]["labels"] = labels
        out.append({"apiVersion": "apps/v1", "kind": "Deployment", "metadata": {"name": pod},
                    "spec": {"replicas": 1, "selector": {"matchLabels": labels},
                             "template": template}})
    return out


def convert(manifest, discovery_ip, run_config=None):
    with open(manifest) as f:
        docs = list(yaml.safe_load_all(f))
    configmap, first, rest = None, [], []
    for d in docs:
        kind = d["kind"]
        if kind == "ConfigMap":
            configmap = copy.deepcopy(d)
            text = configmap["data"]["run.pbtxt"]
            if run_config:
                with open(run_config) as f:
                    text = f.read()
            configmap["data"]["run.pbtxt"] = text.replace(
                '"mtq-discovery:11811"', '"%s:11811"' % discovery_ip)
        elif kind == "Deployment" and d["metadata"]["name"] == "mtq-discovery":
            first.append(d)
        elif kind == "Deployment":
            rest.append(d)
        elif kind == "StatefulSet":
            rest.extend(replicas_of(d))
    return configmap, first + rest


def indexed_job(manifest, indices=None):
    """An Indexed Job's manifest as podman plays it: its ConfigMaps and
    claims, and one Pod per completion index (all, or `indices`) with
    JOB_COMPLETION_INDEX set as the Job controller would, the Job's
    restartPolicy kept (podman restarts a failed pod, as the Job's retries
    would, with the same index)."""
    with open(manifest) as f:
        docs = list(yaml.safe_load_all(f))
    out, jobs = [], []
    for d in docs:
        if d["kind"] == "Job":
            jobs.append(d)
        elif d["kind"] in ("ConfigMap", "PersistentVolumeClaim"):
            out.append(copy.deepcopy(d))
    for job in jobs:
        spec = job["spec"]
        if spec.get("completionMode") != "Indexed":
            raise ValueError("%s: job %s is not an Indexed Job (completionMode: Indexed)" % (
                manifest, job["metadata"]["name"]))
        for i in (range(spec["completions"]) if indices is None else indices):
            template = copy.deepcopy(spec["template"])
            (container,) = template["spec"]["containers"]
            container["env"] = [e for e in container.get("env", [])
                                if e["name"] != "JOB_COMPLETION_INDEX"] + \
                [{"name": "JOB_COMPLETION_INDEX", "value": str(i)}]
            labels = dict(template.get("metadata", {}).get("labels", {}),
                          **{"batch.kubernetes.io/job-completion-index": str(i)})
            out.append({"apiVersion": "v1", "kind": "Pod",
                        "metadata": {"name": "%s-%d" % (job["metadata"]["name"], i),
                                     "labels": labels},
                        "spec": template["spec"]})
    return out


def main(manifest, discovery_ip, out_dir, run_config=None):
    configmap, pods = convert(manifest, discovery_ip, run_config)
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "configmap.yaml"), "w") as f:
        yaml.safe_dump(configmap, f, sort_keys=False)
    with open(os.path.join(out_dir, "pods.yaml"), "w") as f:
        yaml.safe_dump_all(pods, f, sort_keys=False)


if __name__ == "__main__":
    if len(sys.argv) >= 2 and sys.argv[1] == "--job":
        if len(sys.argv) < 4:
            sys.exit("usage: podman_play.py --job MANIFEST OUT_DIR [I,J,...]")
        # podman_play.py --job MANIFEST OUT_DIR [I,J,...]: OUT_DIR/job.yaml
        os.makedirs(sys.argv[3], exist_ok=True)
        chosen = [int(x) for x in sys.argv[4].split(",")] if len(sys.argv) > 4 else None
        with open(os.path.join(sys.argv[3], "job.yaml"), "w") as f:
            yaml.safe_dump_all(indexed_job(sys.argv[2], chosen), f, sort_keys=False)
    else:
        main(*sys.argv[1:])
