#!/usr/bin/env python3
"""The secured variant of the Kubernetes manifests, made from them:

  deploy/k8s/secure.py deploy/k8s/mtqwale.yaml > deploy/k8s/mtqwale-secured.yaml

The same workloads with DDS Security on (certificates from the Secrets that
`launch/mtq security secrets DIR` prints, mounted under /etc/mtqwale/secrets/,
which the entry point turns into the folder dds.security.dir names), and
unicast discovery (PEERS) to the stateful pods' headless Services in place of
the discovery server, which Fast DDS 2.9 cannot secure. Each pod mounts only
its own identity's Secret and the probe's (which reads mtq/status only): the
actors are one StatefulSet each (mtq-actor-I, actor I), since a StatefulSet's
pods cannot each mount a Secret of their own; scale them by regenerating with
`--actors N`. tests/launcher/test_k8s.py checks that the shipped file is this
script's output.
"""
import argparse
import copy
import re
import sys

import yaml

HEADER = """\
# mtqwale on Kubernetes with DDS Security on: made by deploy/k8s/secure.py
# from mtqwale.yaml (edit that, then run the script). Before applying it:
#   launch/mtq security init sec actor:0 actor:1 replay:0 learner:0 discriminator:0
#   (more actors: deploy/k8s/secure.py --actors N, and their identities)
#   launch/mtq security secrets sec | kubectl apply -f -
#   kubectl apply -f deploy/k8s/mtqwale-secured.yaml
# deploy/k8s/README.md: the Secrets, the headless Services, scaling the actors.
"""
# Discovery: every workload's pods by the names of their headless Services
# (each name every pod's address), so that a pod that starts, or starts
# again at a new address, reaches all the others itself; and 127.0.0.1, the
# pod's own processes (its probes watch its process's mtq/status).
SERVICES = ("mtq-replay", "mtq-learner", "mtq-discriminator", "mtq-actor")
PEERS = ("127.0.0.1",) + SERVICES
SECURITY_DIR = "/tmp/mtq-security"  # the entry point assembles it (entrypoint.sh)
SECRETS_MOUNT = "/etc/mtqwale/secrets"
UID = 10001  # the image's user mtq (deploy/container/Containerfile)

DDS = """\
dds {
  domain_id: 42
  participant_profile: "mtq_participant_udp"  # pods share no /dev/shm
  # Authenticated, access-controlled and encrypted (docs/security.md): the
  # certificates of the Secrets, assembled by the entry point.
  security { enabled: true dir: "%s" }
  # Unicast discovery to every workload's headless Service and this pod.
  discovery { mode: PEERS %s }
}
""" % (SECURITY_DIR, " ".join('peers: "%s"' % p for p in PEERS))


def secured_config(text):
    text, n = re.subn(r"^dds \{\n.*?^\}\n", DDS, text, count=1, flags=re.S | re.M)
    if n != 1:
        raise ValueError("the ConfigMap's run.pbtxt has no dds block")
    return re.sub(r'^ *process \{ role: "discovery".*\n', "", text, flags=re.M)


def identity_secret(identity):
    """The Secret of an identity (launch/mtqlib/security.py k8s_secret_name)."""
    return "mtq-identity-" + identity


def secure_pod(spec, identity):
    # fsGroup: the Secrets' files readable by the image's user; its volumes
    # are chowned only when their top is not the group's already.
    spec["securityContext"] = dict(spec.get("securityContext", {}), runAsUser=UID,
                                   runAsGroup=UID, fsGroup=UID,
                                   fsGroupChangePolicy="OnRootMismatch")
    secrets = ["mtq-security", identity_secret(identity)]
    if identity != "operator":
        secrets.append("mtq-identity-probe")  # the probes read mtq/status, nothing else
    volumes = spec.setdefault("volumes", [])
    (container,) = spec["containers"]
    mounts = container.setdefault("volumeMounts", [])
    for secret in secrets:
        name = secret[len("mtq-"):]  # the volume's, in the pod
        volumes.append({"name": name, "secret": {"secretName": secret, "defaultMode": 0o440}})
        mounts.append({"name": name, "mountPath": "%s/%s" % (SECRETS_MOUNT, name),
                       "readOnly": True})


def headless_service(component):
    name = "mtq-" + component
    return {"apiVersion": "v1", "kind": "Service",
            "metadata": {"name": name, "labels": {"app.kubernetes.io/part-of": "mtqwale"}},
            # Headless: the name is its pods' own addresses, so that unicast
            # discovery reaches every port of them; listed before they are
            # ready, since readiness itself needs discovery.
            "spec": {"clusterIP": "None", "publishNotReadyAddresses": True,
                     "selector": {"app.kubernetes.io/component": component}}}


def actor_sets(actors, n):
    """The actors' StatefulSet as n of one replica each: mtq-actor-I is actor I
    (MTQ_ID), with actor I's identity alone."""
    out = []
    for i in range(n):
        d = copy.deepcopy(actors)
        d["metadata"]["name"] = "mtq-actor-%d" % i
        d["spec"]["replicas"] = 1
        d["spec"]["selector"]["matchLabels"]["mtqwale/actor"] = str(i)
        d["spec"]["template"]["metadata"]["labels"]["mtqwale/actor"] = str(i)
        (container,) = d["spec"]["template"]["spec"]["containers"]
        container["env"] = [e for e in container.get("env", [])
                            if e["name"] != "MTQ_ID_FROM_HOSTNAME"] + \
            [{"name": "MTQ_ID", "value": str(i)}]
        secure_pod(d["spec"]["template"]["spec"], "actor-%d" % i)
        out.append(d)
    return out


def secure(docs, actors=None):
    """The secured manifest's documents; `actors`: how many (default the
    manifest's replicas)."""
    out = []
    for d in docs:
        d = copy.deepcopy(d)
        kind, name = d["kind"], d["metadata"]["name"]
        if name == "mtq-discovery":
            continue  # the discovery server's Deployment and Service
        if kind == "ConfigMap":
            d["data"]["run.pbtxt"] = secured_config(d["data"]["run.pbtxt"])
        elif name == "mtq-actor" and kind == "StatefulSet":
            out += actor_sets(d, actors if actors is not None else d["spec"]["replicas"])
            out.append(headless_service("actor"))
            continue
        elif kind in ("Deployment", "StatefulSet", "Job"):
            component = d["metadata"]["labels"]["app.kubernetes.io/component"]
            secure_pod(d["spec"]["template"]["spec"],
                       "operator" if component == "export-prior" else component + "-0")
        out.append(d)
        if name in SERVICES:
            out.append(headless_service(name[len("mtq-"):]))
    return out


def literal_blocks(dumper, text):
    """Multi-line strings (the run config) as `|` blocks, as in mtqwale.yaml."""
    return dumper.represent_scalar("tag:yaml.org,2002:str", text,
                                   style="|" if "\n" in text else None)


def main(argv):
    ap = argparse.ArgumentParser(prog="secure.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("manifest")
    ap.add_argument("--actors", type=int, help="how many actors (default: the manifest's replicas)")
    args = ap.parse_args(argv)
    with open(args.manifest) as f:
        docs = list(yaml.safe_load_all(f))
    yaml.SafeDumper.add_representer(str, literal_blocks)
    sys.stdout.write(HEADER)
    yaml.safe_dump_all(secure(docs, args.actors), sys.stdout, sort_keys=False, width=100)


if __name__ == "__main__":
    main(sys.argv[1:])
