"""DDS Security files for a cluster (docs/security.md), made with Debian's openssl:

  DIR/identity_ca.{pem,key}     signs every process's certificate
  DIR/permissions_ca.{pem,key}  signs the governance and every permissions document
  DIR/governance.{xml,p7s}      what the domain protects
  DIR/identity_crl.pem          the identity CA's revocation list (security revoke)
  DIR/identities/NAME/          one per process (role-id), plus monitor and operator:
      cert.pem key.pem permissions.xml permissions.p7s
  DIR/ca/                       openssl's CA database (serials, issued certificates)

The .key files of the CAs stay on the machine that issues; a host gets the two
CA certificates, the governance and its own identities' folders.

  launch/mtq security init DIR [ROLE:ID ...] [--config C] [--days N]
  launch/mtq security issue DIR ROLE:ID [--days N | --not-before T --not-after T]
  launch/mtq security revoke DIR ROLE:ID   the identity's certificate into the CRL
  launch/mtq security list DIR
  launch/mtq security secrets DIR     Kubernetes Secrets of the folder (deploy/k8s)
"""
import base64
import datetime
import json
import os
import re
import shutil
import subprocess
import sys

from .errors import LaunchError
from .layout import read_cluster
from .paths import ROOT
from .processes import run_tool

# What each role publishes and reads: the grants of its permissions document.
# The tools that only watch are "monitor"; mtq-control is "operator". Fast DDS's
# statistics writers (dds.statistics) are the processes' own, readable by monitors.
STATISTICS = "_fastdds_statistics_*"
ROLE_TOPICS = {
    "actor": (["mtq/status", "mtq/transitions", "mtq/metrics", STATISTICS],
              ["mtq/policy", "mtq/control"]),
    "replay": (["mtq/status", "mtq/sample_reply", STATISTICS],
               ["mtq/transitions", "mtq/sample_request", "mtq/control"]),
    "learner": (["mtq/status", "mtq/policy", "mtq/sample_request", STATISTICS],
                ["mtq/sample_reply", "mtq/discriminator"]),
    "discriminator": (["mtq/status", "mtq/discriminator", "mtq/sample_request", STATISTICS],
                      ["mtq/life_transitions", "mtq/sample_reply"]),
    "heartbeat": (["mtq/status", STATISTICS], []),
    "monitor": ([], ["mtq/*", STATISTICS]),
    "probe": ([], ["mtq/status"]),
    "operator": (["mtq/control"], []),
    # mtq-bench's transport benchmarks only (its own mtq/bench/ topics beside
    # the real ones): issued only in a benchmark's own CA (init --bench), which
    # no run may use (BENCHMARK_CA).
    "bench": (["mtq/*"], ["mtq/*"]),
}
# What a single life's actor (mtq-life-actor, actor.single_life) publishes
# besides an actor's grants: its transitions for the discriminator. Training
# actors do not get it (`security init --config` of a single life's config,
# or `security issue --life`).
LIFE_ACTOR_TOPICS = ["mtq/life_transitions"]
# The marker of a folder made by `security init DIR --bench`.
BENCHMARK_CA = "BENCHMARK_CA"
ORGANIZATION = "mtqwale"
DOMAINS = (0, 232)  # every domain id a run config may name (dds.domain_id)
RUN_CA_DAYS = 365   # a run's own CA and identities (run_security_text)


def role_of(name):
    """The role of an identity name: "actor-3" -> "actor", "monitor" -> "monitor"."""
    role = name.rsplit("-", 1)[0] if re.fullmatch(r"[a-z_]+-\d+", name) else name
    if role not in ROLE_TOPICS:
        raise LaunchError("no role '%s' (identity %s); roles: %s"
                          % (role, name, ", ".join(sorted(ROLE_TOPICS))), 2)
    return role


def identity_name(spec):
    """ROLE:ID (or ROLE for monitor, operator and probe) -> the identity's folder name."""
    role, _, ident = spec.partition(":")
    if role in ("monitor", "operator", "probe") and not ident:
        return role
    if not ident.isdigit():
        raise LaunchError("identity '%s' is not ROLE:ID (actor:3) or monitor or operator" % spec, 2)
    name = "%s-%d" % (role, int(ident))
    role_of(name)
    return name


def openssl(*argv, cwd=None):
    p = subprocess.run(["openssl"] + list(argv), capture_output=True, text=True, cwd=cwd)
    if p.returncode != 0:
        raise LaunchError("openssl %s failed: %s" % (argv[0], p.stderr.strip()))
    return p.stdout


def write(path, text, mode=0o644):
    with open(path, "w") as f:
        f.write(text)
    os.chmod(path, mode)


def new_key(path):
    openssl("genpkey", "-algorithm", "EC", "-pkeyopt", "ec_paramgen_curve:P-256", "-out", path)
    os.chmod(path, 0o600)


def make_ca(d, name, cn, days, ca_dir):
    key, cert = os.path.join(ca_dir, name + ".key"), os.path.join(d, name + ".pem")
    new_key(key)
    openssl("req", "-x509", "-new", "-key", key, "-sha256", "-days", str(days),
            "-subj", "/O=%s/CN=%s" % (ORGANIZATION, cn),
            "-addext", "basicConstraints=critical,CA:TRUE",
            "-addext", "keyUsage=critical,digitalSignature,keyCertSign,cRLSign", "-out", cert)


def ca_config(d, ca_dir):
    """openssl ca's config for the identity CA (written on first use)."""
    ca = os.path.join(ca_dir, "ca")
    path = os.path.join(ca, "identity_ca.cnf")
    if not os.path.exists(path):
        os.makedirs(os.path.join(ca, "issued"), exist_ok=True)
        write(os.path.join(ca, "index.txt"), "")
        write(os.path.join(ca, "serial"), "1000\n")
        write(path, """[ ca ]
default_ca = identity_ca
[ identity_ca ]
database = {ca}/index.txt
new_certs_dir = {ca}/issued
serial = {ca}/serial
certificate = {d}/identity_ca.pem
private_key = {keys}/identity_ca.key
default_md = sha256
policy = subject
unique_subject = no
email_in_dn = no
x509_extensions = participant
[ subject ]
organizationName = supplied
commonName = supplied
[ participant ]
basicConstraints = critical,CA:FALSE
keyUsage = critical,digitalSignature,keyAgreement
""".format(ca=ca, d=os.path.abspath(d), keys=os.path.abspath(ca_dir)))
    return path


def sign(d, xml, p7s, ca_dir):
    openssl("smime", "-sign", "-text", "-in", xml, "-out", p7s,
            "-signer", os.path.join(d, "permissions_ca.pem"),
            "-inkey", os.path.join(ca_dir, "permissions_ca.key"))


def governance_xml():
    # Discovery and liveliness encrypted, every RTPS message signed (GMAC);
    # on mtq/ topics the data is encrypted and its submessages signed, and
    # only granted participants may read or write. Other topics (Fast DDS's
    # statistics) are access-controlled, not protected.
    rule = """        <topic_rule>
          <topic_expression>{expr}</topic_expression>
          <enable_discovery_protection>{prot}</enable_discovery_protection>
          <enable_liveliness_protection>{prot}</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>{meta}</metadata_protection_kind>
          <data_protection_kind>{data}</data_protection_kind>
        </topic_rule>
"""
    return """<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>{lo}</min><max>{hi}</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>SIGN</rtps_protection_kind>
      <topic_access_rules>
{mtq}{other}      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
""".format(lo=DOMAINS[0], hi=DOMAINS[1],
           mtq=rule.format(expr="mtq/*", prot="true", meta="SIGN", data="ENCRYPT"),
           other=rule.format(expr="*", prot="false", meta="NONE", data="NONE"))


def permissions_xml(name, subject, not_before, not_after, life=False):
    publish, subscribe = ROLE_TOPICS[role_of(name)]
    if life:
        if role_of(name) != "actor":
            raise LaunchError("only an actor can be a single life's actor (%s)" % name, 2)
        publish = publish + LIFE_ACTOR_TOPICS

    def topics(tag, names):
        if not names:
            return ""
        inner = "".join("            <topic>%s</topic>\n" % t for t in names)
        return "        <%s><topics>\n%s          </topics></%s>\n" % (tag, inner, tag)

    return """<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="{name}">
      <subject_name>{subject}</subject_name>
      <validity><not_before>{nb}</not_before><not_after>{na}</not_after></validity>
      <allow_rule>
        <domains><id_range><min>{lo}</min><max>{hi}</max></id_range></domains>
{pub}{sub}      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
""".format(name=name, subject=subject, nb=not_before, na=not_after, lo=DOMAINS[0],
           hi=DOMAINS[1], pub=topics("publish", publish), sub=topics("subscribe", subscribe))


def asn1_time(t):
    return t.strftime("%Y%m%d%H%M%SZ")


def xml_time(t):
    return t.strftime("%Y-%m-%dT%H:%M:%S")


def parse_time(text):
    try:
        t = datetime.datetime.fromisoformat(text)
    except ValueError:
        raise LaunchError("'%s' is not a time (YYYY-MM-DD or YYYY-MM-DDTHH:MM:SS, UTC)" % text, 2)
    return t.replace(tzinfo=None)


def issue(d, name, days=365, not_before=None, not_after=None, life=False, ca_dir=None):
    """A fresh key, certificate and permissions document for identity `name`
    (replacing any it had: that is how a certificate is rotated), signed with
    the CAs' keys in ca_dir (None: d itself)."""
    ca_dir = ca_dir or d
    if role_of(name) == "bench" and not os.path.exists(os.path.join(d, BENCHMARK_CA)):
        raise LaunchError("%s may read and write every mtq/ topic: it is issued only in a "
                          "benchmark's own CA (`launch/mtq security init DIR --bench`), never in "
                          "a run's (%s)" % (name, d), 2)
    for f in ("identity_ca.key", "permissions_ca.key"):
        if not os.path.exists(os.path.join(ca_dir, f)):
            raise LaunchError("%s has no %s: issue where the CAs were made (security init)"
                              % (ca_dir, f), 2)
    now = datetime.datetime.utcnow().replace(microsecond=0)
    start = not_before or now - datetime.timedelta(minutes=5)  # clocks of other hosts
    end = not_after or now + datetime.timedelta(days=days)
    if end <= start:
        raise LaunchError("the certificate would end (%s) before it starts (%s)" % (end, start), 2)
    out = os.path.join(d, "identities", name)
    tmp = out + ".new"
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    key, csr, cert = (os.path.join(tmp, f) for f in ("key.pem", "req.csr", "cert.pem"))
    new_key(key)
    openssl("req", "-new", "-key", key, "-subj", "/O=%s/CN=%s" % (ORGANIZATION, name), "-out", csr)
    openssl("ca", "-batch", "-notext", "-config", ca_config(d, ca_dir), "-in", csr, "-out", cert,
            "-startdate", asn1_time(start), "-enddate", asn1_time(end))
    os.remove(csr)
    subject = openssl("x509", "-in", cert, "-noout", "-subject", "-nameopt", "RFC2253")
    subject = subject.strip().partition("=")[2].strip()
    xml = os.path.join(tmp, "permissions.xml")
    write(xml, permissions_xml(name, subject, xml_time(start), xml_time(end), life))
    sign(d, xml, os.path.join(tmp, "permissions.p7s"), ca_dir)
    shutil.rmtree(out, ignore_errors=True)
    os.rename(tmp, out)
    return out


def init(d, names, days, bench=False, life=(), ca_dir=None):
    """The CAs, the signed governance and the identities `names` in d; the CAs'
    private keys and openssl's database in ca_dir (None: d itself)."""
    ca_dir = ca_dir or d
    if os.path.exists(os.path.join(d, "identity_ca.pem")):
        raise LaunchError("%s already holds a security folder (identity_ca.pem); add identities "
                          "with `security issue`" % d, 2)
    os.makedirs(os.path.join(d, "identities"), exist_ok=True)
    os.makedirs(ca_dir, mode=0o700, exist_ok=True)
    if bench:
        write(os.path.join(d, BENCHMARK_CA),
              "A benchmark's CA (launch/mtq security init --bench): no run may use it.\n")
    make_ca(d, "identity_ca", "mtqwale identity CA", days + 1, ca_dir)
    make_ca(d, "permissions_ca", "mtqwale permissions CA", days + 1, ca_dir)
    write(os.path.join(d, "governance.xml"), governance_xml())
    sign(d, os.path.join(d, "governance.xml"), os.path.join(d, "governance.p7s"), ca_dir)
    write_crl(d, days, ca_dir)
    for name in names:
        issue(d, name, days, life=name in life, ca_dir=ca_dir)


def write_crl(d, days, ca_dir):
    """DIR/identity_crl.pem from the CA database: every certificate revoked so
    far, valid `days` (processes refuse an expired list)."""
    openssl("ca", "-gencrl", "-batch", "-config", ca_config(d, ca_dir), "-crldays", str(days),
            "-out", os.path.join(d, "identity_crl.pem"))


def revoke(d, name, days=365, ca_dir=None):
    """The certificate of identity `name` into the identity CA's revocation
    list. Processes read the list when they start: restart the others
    (`launch/mtq restart ROLE`) for them to refuse the identity at the
    handshake; the revoked process itself refuses to start."""
    ca_dir = ca_dir or d
    cert = os.path.join(d, "identities", name, "cert.pem")
    if not os.path.exists(cert):
        raise LaunchError("%s has no identity %s to revoke" % (d, name), 2)
    openssl("ca", "-batch", "-config", ca_config(d, ca_dir), "-revoke", cert)
    write_crl(d, days, ca_dir)


def listing(d):
    """(name, role, not_after) of every identity of the folder."""
    root = os.path.join(d, "identities")
    if not os.path.isdir(root):
        raise LaunchError("%s is not a security folder (no identities/)" % d, 2)
    rows = []
    for name in sorted(os.listdir(root)):
        cert = os.path.join(root, name, "cert.pem")
        end = openssl("x509", "-in", cert, "-noout", "-enddate").strip().partition("=")[2]
        rows.append((name, role_of(name), end))
    return rows


# The files every process of a secured cluster reads besides its identity's.
SHARED_FILES = ("identity_ca.pem", "permissions_ca.pem", "governance.p7s", "identity_crl.pem")
IDENTITY_FILES = ("cert.pem", "key.pem", "permissions.p7s")


def k8s_secret_name(identity):
    """The Secret that holds an identity: each its own (deploy/k8s/secure.py
    gives every actor a StatefulSet of its own to mount it)."""
    role_of(identity)
    return "mtq-identity-" + identity


def k8s_secrets(d):
    """Kubernetes Secrets of a security folder, as dicts: `mtq-security` (the
    two CA certificates and the signed governance) and the identities' (keys
    NAME.cert.pem, NAME.key.pem, NAME.permissions.p7s; flat, as a Secret's
    keys are file names). The CAs' keys stay here. The image's entry point
    assembles the folder dds.security.dir names from the mounted Secrets."""
    def data(files):
        out = {}
        for key, path in files:
            with open(path, "rb") as f:
                out[key] = base64.b64encode(f.read()).decode()
        return out

    def secret(name, files):
        return {"apiVersion": "v1", "kind": "Secret", "type": "Opaque",
                "metadata": {"name": name, "labels": {"app.kubernetes.io/part-of": "mtqwale"}},
                "data": data(files)}

    secrets = [secret("mtq-security", [(f, os.path.join(d, f)) for f in SHARED_FILES
                                       if os.path.exists(os.path.join(d, f))])]  # older: no CRL
    groups = {}
    for name, _, _ in listing(d):
        groups.setdefault(k8s_secret_name(name), []).extend(
            ("%s.%s" % (name, f), os.path.join(d, "identities", name, f)) for f in IDENTITY_FILES)
    secrets += [secret(n, files) for n, files in sorted(groups.items())]
    return secrets


def check_identities(config, procs):
    """Before `up` starts anything: with dds.security on, every process of
    `procs` has its identity in the folder (else LaunchError naming them and
    the command that issues them)."""
    p = run_tool("mtq-config", "--config", config, "json", capture=True)
    if p.returncode != 0:
        return  # read_cluster has reported the config's errors
    sec = json.loads(p.stdout).get("dds", {}).get("security", {})
    if not sec.get("enabled"):
        return
    d = sec.get("dir", "security")
    d = d if os.path.isabs(d) else os.path.join(ROOT, d)
    if os.path.exists(os.path.join(d, BENCHMARK_CA)):
        raise LaunchError("%s is a benchmark's CA (its bench identities may read and write every "
                          "mtq/ topic): a run needs its own (`launch/mtq security init DIR "
                          "--config ...`); nothing was started" % d, 2)
    names = ["%s-%d" % (q["role"], q["id"]) for q in procs if q["role"] != "discovery"]
    missing = [n for n in names if not os.path.exists(os.path.join(d, "identities", n, "cert.pem"))]
    if missing:
        raise LaunchError("dds.security is on, and %s has no identity for %s; issue them with "
                          "`launch/mtq security issue %s %s`; nothing was started"
                          % (d, ", ".join(missing), d,
                             " ".join(n.replace("-", ":") for n in missing)), 2)


def single_life_config(config):
    """True if the config's actors are single lives' (actor.single_life)."""
    p = run_tool("mtq-config", "--config", config, "json", capture=True)
    if p.returncode != 0:
        return False  # read_cluster reports the config's errors
    return bool(json.loads(p.stdout).get("actor", {}).get("single_life"))


def cmd_security(args):
    d = args.dir
    if args.action == "init":
        if getattr(args, "bench", False) and args.config:
            raise LaunchError("security init --bench makes a benchmark's CA, which no run may "
                              "use: no --config", 2)
        names = [] if getattr(args, "bench", False) else ["monitor", "operator", "probe"]
        if args.config:
            names += ["%s-%d" % (p["role"], p["id"]) for p in read_cluster(args.config)["process"]
                      if p["role"] != "discovery"]
        names += [identity_name(s) for s in args.identity or []]
        names = list(dict.fromkeys(names))
        life = set()
        if args.config and single_life_config(args.config):
            life = {n for n in names if role_of(n) == "actor"}
        if getattr(args, "life", False):
            life |= {identity_name(s) for s in args.identity or [] if s.startswith("actor:")}
        init(d, names, args.days, bench=getattr(args, "bench", False), life=life,
             ca_dir=args.ca_dir)
        print("security: %s: CAs, governance and %d identities (%s)"
              % (d, len(names), ", ".join(names)))
    elif args.action == "issue":
        if not args.identity:
            raise LaunchError("security issue needs ROLE:ID", 2)
        nb = parse_time(args.not_before) if args.not_before else None
        na = parse_time(args.not_after) if args.not_after else None
        for spec in args.identity:
            print("security: issued %s" % issue(d, identity_name(spec), args.days, nb, na,
                                                life=getattr(args, "life", False),
                                                ca_dir=args.ca_dir))
    elif args.action == "revoke":
        if not args.identity:
            raise LaunchError("security revoke needs ROLE:ID", 2)
        for spec in args.identity:
            revoke(d, identity_name(spec), args.days, ca_dir=args.ca_dir)
            print("security: revoked %s (%s); restart the run's processes for them to refuse it"
                  % (identity_name(spec), os.path.join(d, "identity_crl.pem")))
    elif args.action == "secrets":
        import yaml  # python3-yaml: only this command needs it
        print("# Kubernetes Secrets of %s (launch/mtq security secrets): kubectl apply -f -" % d)
        print(yaml.safe_dump_all(k8s_secrets(d), sort_keys=False), end="")
    else:
        for name, role, end in listing(d):
            print("%-20s %-14s valid until %s" % (name, role, end))
    return 0


def run_ca_dir(run_dir):
    """Where a run's own CAs keep their private keys: beside the run folder,
    not in it, so that no process of the run (each reads and writes its run
    folder only) holds what mints identities."""
    return os.path.abspath(run_dir).rstrip("/") + ".ca"


def run_security_text(config, run_dir, cluster):
    """The config text a run's processes read when the config turns
    dds.security neither on nor off (`dds.insecure_network`): the config with
    security on in RUN/security, made at the run's first start (CAs, the
    signed governance, one identity per process of the layout, monitor and
    operator; the CAs' keys in run_ca_dir) and given what a grown layout
    lacks at a later one. None when the config says what it wants."""
    if cluster.get("secured") or cluster.get("insecure_network"):
        return None
    d, ca_dir = os.path.join(run_dir, "security"), run_ca_dir(run_dir)
    names = ["monitor", "operator"] + ["%s-%d" % (p["role"], p["id"]) for p in cluster["process"]
                                       if p["role"] != "discovery"]
    life = {n for n in names if role_of(n) == "actor"} if single_life_config(config) else set()
    if not os.path.exists(os.path.join(d, "identity_ca.pem")):
        shutil.rmtree(d, ignore_errors=True)
        shutil.rmtree(ca_dir, ignore_errors=True)  # a removed run folder's keys
        init(d, names, RUN_CA_DAYS, life=life, ca_dir=ca_dir)
    else:
        for name in names:
            if not os.path.exists(os.path.join(d, "identities", name, "cert.pem")):
                issue(d, name, RUN_CA_DAYS, life=name in life, ca_dir=ca_dir)
    p = run_tool("mtq-config", "--config", config, "secured", "--security-dir",
                 os.path.abspath(d), capture=True)
    if p.returncode != 0:
        raise LaunchError(p.stderr.strip() or "mtq-config secured failed", 2)
    return p.stdout


def issue_for_run(run_dir, name, life=False):
    """An identity for a process added to a run with its own CA (`add actor`);
    nothing for a run whose security is the operator's (or off)."""
    d, ca_dir = os.path.join(run_dir, "security"), run_ca_dir(run_dir)
    if os.path.exists(os.path.join(ca_dir, "identity_ca.key")) and not os.path.exists(
            os.path.join(d, "identities", name, "cert.pem")):
        issue(d, name, RUN_CA_DAYS, life=life, ca_dir=ca_dir)


def warn_insecure():
    """`--insecure` says so at every start."""
    sys.stderr.write(
        "mtq: WARNING: DDS Security off (--insecure): every user of this host can read this "
        "run's mtq/ topics (the policy's weights too, also from Fast DDS's shared-memory "
        "segments in /dev/shm), write transitions to it and stop it.\n")
    sys.stderr.flush()
