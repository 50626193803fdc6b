#!/usr/bin/env python3
"""The Kubernetes manifests as podman 4.3 can play them (`podman kube play`
knows Pods, Deployments, PersistentVolumeClaims and ConfigMaps, not
StatefulSets, Services, Jobs or Secret volumes):

  deploy/k8s/podman_play.py MANIFEST FIRST_IP OUT_DIR [RUN_CONFIG]
      [--secrets SECRETS.yaml] [--prefix NAME]
  podman kube play --network NET $(cat OUT_DIR/play-args) OUT_DIR/pods.yaml

writes OUT_DIR/pods.yaml: each StatefulSet replica as a Deployment of one
whose MTQ_ID is the ordinal (where the pod takes it from its hostname) and whose volume claim is a PersistentVolumeClaim
of its own (a podman volume). Where no Service name resolves:
  - mtqwale.yaml: the discovery server's Deployment first, at FIRST_IP, which
    the run config names in place of the Service's name;
  - mtqwale-secured.yaml: each pod at FIRST_IP and the addresses after it,
    every pod given the headless Services' names of the others (hostAliases).
OUT_DIR/configmap.yaml is the run config (RUN_CONFIG's text, if given);
the Secrets of SECRETS.yaml (`launch/mtq security secrets`) become ConfigMaps
(OUT_DIR/secret-NAME.yaml; podman 4.3 crashes on Secret volumes) mounted where
the Secrets would be. OUT_DIR/play-args holds the `--ip` and `--configmap`
arguments, OUT_DIR/volumes the volumes the play makes (for removing them).
`--prefix NAME` names everything NAME-... in place of mtq-... (two plays at
once on one machine).

  deploy/k8s/podman_play.py --job deploy/k8s/lives-job.yaml OUT_DIR [I,J,...]

writes OUT_DIR/job.yaml: an Indexed Job as one Pod per completion index
(all, or the listed ones) with JOB_COMPLETION_INDEX set, its ConfigMap and
claim beside them.
"""
import argparse
import base64
import copy
import ipaddress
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
        env = container.get("env", [])
        if any(e["name"] == "MTQ_ID_FROM_HOSTNAME" for e in env):  # the id is the ordinal
            container["env"] = [e for e in env if e["name"] not in (
                "MTQ_ID", "MTQ_ID_FROM_HOSTNAME")] + [{"name": "MTQ_ID", "value": str(ordinal)}]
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


def secret_as_configmap(secret):
    """A Secret's data, decoded, as a ConfigMap of the same name."""
    return {"apiVersion": "v1", "kind": "ConfigMap", "metadata": {"name": secret["metadata"]["name"]},
            "data": {k: base64.b64decode(v).decode() for k, v in secret["data"].items()}}


def renamer(prefix):
    """mtq-X -> PREFIX-X, run-mtq-X -> run-PREFIX-X (claims)."""
    def rename(name):
        for head in ("mtq-", "run-mtq-"):
            if name.startswith(head):
                return head.replace("mtq", prefix) + name[len(head):]
        return name
    return rename


def rename_all(docs, rename):
    for d in docs:
        d["metadata"]["name"] = rename(d["metadata"]["name"])
        spec = d.get("spec", {}).get("template", {}).get("spec", {})
        for v in spec.get("volumes", []):
            if "persistentVolumeClaim" in v:
                v["persistentVolumeClaim"]["claimName"] = rename(
                    v["persistentVolumeClaim"]["claimName"])
            if "configMap" in v:
                v["configMap"]["name"] = rename(v["configMap"]["name"])
        template_labels = d.get("spec", {}).get("template", {}).get("metadata", {}).get("labels")
        for labels in (d.get("spec", {}).get("selector", {}).get("matchLabels"), template_labels):
            if labels and "statefulset.kubernetes.io/pod-name" in labels:
                labels["statefulset.kubernetes.io/pod-name"] = rename(
                    labels["statefulset.kubernetes.io/pod-name"])


def convert(manifest, first_ip, run_config=None, secrets=(), prefix="mtq"):
    """(configmaps, pods, ips): the run config's ConfigMap first, then the
    Secrets'; the Deployments and claims to play; the `--ip` of each pod in
    the order of `pods`."""
    with open(manifest) as f:
        docs = list(yaml.safe_load_all(f))
    configmap, first, rest, headless = None, [], [], []
    for d in docs:
        kind = d["kind"]
        if kind == "ConfigMap":
            configmap = copy.deepcopy(d)
            text = configmap["data"]["run.pbtxt"]
            if run_config:
                with open(run_config) as f:
                    text = f.read()
            configmap["data"]["run.pbtxt"] = text.replace(
                '"mtq-discovery:11811"', '"%s:11811"' % first_ip)
        elif kind == "Deployment" and d["metadata"]["name"] == "mtq-discovery":
            first.append(copy.deepcopy(d))
        elif kind == "Deployment":
            rest.append(copy.deepcopy(d))
        elif kind == "StatefulSet":
            rest.extend(replicas_of(d))
        elif kind == "Service" and d["spec"].get("clusterIP") == "None":
            headless.append(d)
    pods = first + rest
    workloads = [d for d in pods if d["kind"] == "Deployment"]
    ips = [first_ip] if first else []
    if headless:
        # Every pod at an address of its own, and each headless Service's
        # name that of the pod its selector picks, in every pod's /etc/hosts.
        base = ipaddress.ip_address(first_ip)
        ips = [str(base + i) for i in range(len(workloads))]
        aliases = []
        for service in headless:  # a name per pod its selector picks (/etc/hosts: multi on)
            want = service["spec"]["selector"].items()
            aliases += [{"ip": ips[i], "hostnames": [service["metadata"]["name"]]}
                        for i, d in enumerate(workloads)
                        if want <= d["spec"]["template"]["metadata"]["labels"].items()]
        for d in workloads:
            d["spec"]["template"]["spec"]["hostAliases"] = aliases
    secret_maps = [secret_as_configmap(s) for s in secrets]
    for d in workloads:
        for v in d["spec"]["template"]["spec"].get("volumes", []):
            if "secret" in v:
                v["configMap"] = {"name": v.pop("secret")["secretName"]}
    configmaps = [configmap] + secret_maps
    rename = renamer(prefix)
    rename_all(configmaps + pods, rename)
    return configmaps, pods, ips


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


def write_play(out_dir, configmaps, pods, ips):
    os.makedirs(out_dir, exist_ok=True)
    paths = []
    for i, cm in enumerate(configmaps):
        name = "configmap.yaml" if i == 0 else "secret-%s.yaml" % cm["metadata"]["name"]
        paths.append(os.path.join(out_dir, name))
        with open(paths[-1], "w") as f:
            yaml.safe_dump(cm, f, sort_keys=False)
    with open(os.path.join(out_dir, "pods.yaml"), "w") as f:
        yaml.safe_dump_all(pods, f, sort_keys=False)
    with open(os.path.join(out_dir, "play-args"), "w") as f:
        f.write(" ".join(["--ip %s" % ip for ip in ips] + ["--configmap " + ",".join(paths)]) + "\n")
    # podman makes a volume for each claim and for each ConfigMap a pod mounts.
    volumes = [cm["metadata"]["name"] for cm in configmaps] + \
        [d["metadata"]["name"] for d in pods if d["kind"] == "PersistentVolumeClaim"]
    with open(os.path.join(out_dir, "volumes"), "w") as f:
        f.write("\n".join(volumes) + "\n")


def main(argv):
    if argv and argv[0] == "--job":
        if len(argv) < 3:
            sys.exit("usage: podman_play.py --job MANIFEST OUT_DIR [I,J,...]")
        os.makedirs(argv[2], exist_ok=True)
        chosen = [int(x) for x in argv[3].split(",")] if len(argv) > 3 else None
        with open(os.path.join(argv[2], "job.yaml"), "w") as f:
            yaml.safe_dump_all(indexed_job(argv[1], chosen), f, sort_keys=False)
        return
    ap = argparse.ArgumentParser(prog="podman_play.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("manifest")
    ap.add_argument("first_ip")
    ap.add_argument("out_dir")
    ap.add_argument("run_config", nargs="?")
    ap.add_argument("--secrets", help="the Secrets (launch/mtq security secrets DIR)")
    ap.add_argument("--prefix", default="mtq", help="NAME-... in place of mtq-...")
    args = ap.parse_args(argv)
    secrets = []
    if args.secrets:
        with open(args.secrets) as f:
            secrets = [d for d in yaml.safe_load_all(f) if d and d["kind"] == "Secret"]
    write_play(args.out_dir, *convert(args.manifest, args.first_ip, args.run_config, secrets,
                                      args.prefix))


if __name__ == "__main__":
    main(sys.argv[1:])
