#!/usr/bin/env python3
"""The secured variant of the Kubernetes manifests, made from them:

  deploy/k8s/secure.py deploy/k8s/mtqwale.yaml > deploy/k8s/mtqwale-secured.yaml

The same workloads with DDS Security on (certificates from the Secrets that
`launch/mtq security secrets DIR` prints, mounted under /etc/mtqwale/secrets/,
which the entry point turns into the folder dds.security.dir names), and
unicast discovery (PEERS) to the stateful pods' headless Services in place of
the discovery server, which Fast DDS 2.9 cannot secure. tests/launcher/
test_k8s.py checks that the shipped file is this script's output.
"""
import copy
import re
import sys

import yaml

HEADER = """\
# mtqwale on Kubernetes with DDS Security on: made by deploy/k8s/secure.py
# from mtqwale.yaml (edit that, then run the script). Before applying it:
#   launch/mtq security init sec actor:0 actor:1 replay:0 learner:0 discriminator:0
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


def identity_secret(component):
    """The Secret of a workload's own identity (launch/mtqlib/security.py
    k8s_secret_name): the actors share one."""
    return {"actor": "mtq-identity-actors", "export-prior": "mtq-identity-operator"}.get(
        component, "mtq-identity-%s-0" % component)


def secure_pod(spec, component):
    # fsGroup: the Secrets' files readable by the image's user; its volumes
    # are chowned only when their top is not the group's already.
    spec["securityContext"] = {"runAsUser": UID, "runAsGroup": UID, "fsGroup": UID,
                               "fsGroupChangePolicy": "OnRootMismatch"}
    secrets = ["mtq-security", identity_secret(component)]
    if component != "export-prior":
        secrets.append("mtq-identity-monitor")  # the probes watch mtq/status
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


def secure(docs):
    out = []
    for d in docs:
        d = copy.deepcopy(d)
        kind, name = d["kind"], d["metadata"]["name"]
        if name == "mtq-discovery":
            continue  # the discovery server's Deployment and Service
        if kind == "ConfigMap":
            d["data"]["run.pbtxt"] = secured_config(d["data"]["run.pbtxt"])
        elif kind in ("Deployment", "StatefulSet", "Job"):
            component = d["metadata"]["labels"]["app.kubernetes.io/component"]
            secure_pod(d["spec"]["template"]["spec"], component)
        out.append(d)
        if name in SERVICES:
            out.append(headless_service(name[len("mtq-"):]))
    return out


def literal_blocks(dumper, text):
    """Multi-line strings (the run config) as `|` blocks, as in mtqwale.yaml."""
    return dumper.represent_scalar("tag:yaml.org,2002:str", text,
                                   style="|" if "\n" in text else None)


def main(manifest):
    with open(manifest) as f:
        docs = list(yaml.safe_load_all(f))
    yaml.SafeDumper.add_representer(str, literal_blocks)
    sys.stdout.write(HEADER)
    yaml.safe_dump_all(secure(docs), sys.stdout, sort_keys=False, width=100)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: secure.py deploy/k8s/mtqwale.yaml > deploy/k8s/mtqwale-secured.yaml")
    main(sys.argv[1])
