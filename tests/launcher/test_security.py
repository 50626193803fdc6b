"""mtqlib.security: identity names, the grants of every role, and a real
security folder made with openssl (verified with openssl itself)."""
import os
import re
import subprocess

import pytest

from mtqlib import security
from mtqlib.errors import LaunchError


def openssl(*argv):
    return subprocess.run(["openssl"] + list(argv), capture_output=True, text=True)


def test_identity_names_and_roles():
    assert security.identity_name("actor:3") == "actor-3"
    assert security.identity_name("monitor") == "monitor"
    assert security.identity_name("operator") == "operator"
    assert security.role_of("discriminator-0") == "discriminator"
    for bad in ("actor", "actor:x", "wizard:1", "actor:-1"):
        with pytest.raises(LaunchError):
            security.identity_name(bad)


def grants(xml, tag):
    m = re.search(r"<%s><topics>(.*?)</topics></%s>" % (tag, tag), xml, re.S)
    return set(re.findall(r"<topic>([^<]+)</topic>", m.group(1))) if m else set()


# What each role may publish and read, written out here (not read from
# security.ROLE_TOPICS, which makes the documents): docs/security.md's table.
S = "_fastdds_statistics_*"
EXPECTED_GRANTS = {
    "actor-0": ({"mtq/status", "mtq/transitions", "mtq/metrics", S},
                {"mtq/policy", "mtq/control"}),
    "replay-0": ({"mtq/status", "mtq/sample_reply", S},
                 {"mtq/transitions", "mtq/sample_request", "mtq/control"}),
    "learner-0": ({"mtq/status", "mtq/policy", "mtq/sample_request", S},
                  {"mtq/sample_reply", "mtq/discriminator"}),
    "discriminator-0": ({"mtq/status", "mtq/discriminator", "mtq/sample_request", S},
                        {"mtq/life_transitions", "mtq/sample_reply"}),
    "heartbeat-2": ({"mtq/status", S}, set()),
    "monitor": (set(), {"mtq/*", S}),
    "probe": (set(), {"mtq/status"}),
    "operator": ({"mtq/control"}, set()),
}


@pytest.mark.parametrize("name", sorted(EXPECTED_GRANTS))
def test_every_role_gets_exactly_its_grants(name):
    xml = security.permissions_xml(name, "CN=%s,O=mtqwale" % name, "2026-01-01T00:00:00",
                                   "2027-01-01T00:00:00")
    publish, subscribe = EXPECTED_GRANTS[name]
    assert grants(xml, "publish") == publish
    assert grants(xml, "subscribe") == subscribe
    assert "<default>DENY</default>" in xml
    assert "<subject_name>CN=%s,O=mtqwale</subject_name>" % name in xml


def test_only_the_learner_publishes_policy_and_only_actors_transitions():
    publishers = lambda topic: {r for r, (pub, _) in security.ROLE_TOPICS.items()
                                if topic in pub}
    assert publishers("mtq/policy") == {"learner"}
    assert publishers("mtq/transitions") == {"actor"}
    assert publishers("mtq/control") == {"operator"}
    assert security.ROLE_TOPICS["monitor"][0] == []


def test_init_and_issue_make_files_openssl_verifies(tmp_path):
    d = str(tmp_path / "sec")
    security.init(d, ["actor-0", "monitor"], days=30)
    ca = os.path.join(d, "identity_ca.pem")
    pca = os.path.join(d, "permissions_ca.pem")
    actor = os.path.join(d, "identities", "actor-0")
    assert openssl("verify", "-CAfile", ca, os.path.join(actor, "cert.pem")).returncode == 0
    for doc in (os.path.join(d, "governance.p7s"), os.path.join(actor, "permissions.p7s")):
        p = openssl("smime", "-verify", "-in", doc, "-CAfile", pca)
        assert p.returncode == 0, p.stderr
    assert oct(os.stat(os.path.join(actor, "key.pem")).st_mode & 0o777) == "0o600"
    assert oct(os.stat(os.path.join(d, "identity_ca.key")).st_mode & 0o777) == "0o600"
    subject = openssl("x509", "-in", os.path.join(actor, "cert.pem"), "-noout", "-subject",
                      "-nameopt", "RFC2253").stdout
    assert subject.strip() == "subject=CN=actor-0,O=mtqwale"
    # Rotation: a new key and certificate under the same name.
    old_key = open(os.path.join(actor, "key.pem")).read()
    old_serial = openssl("x509", "-in", os.path.join(actor, "cert.pem"), "-noout",
                         "-serial").stdout
    security.issue(d, "actor-0", days=30)
    assert open(os.path.join(actor, "key.pem")).read() != old_key
    assert openssl("x509", "-in", os.path.join(actor, "cert.pem"), "-noout",
                   "-serial").stdout != old_serial
    assert not os.path.exists(actor + ".new")
    # A window in the past: issued, and openssl calls it expired.
    security.issue(d, "actor-1", not_before=security.parse_time("2020-01-01"),
                   not_after=security.parse_time("2020-01-02"))
    p = openssl("verify", "-CAfile", ca, os.path.join(d, "identities", "actor-1", "cert.pem"))
    assert p.returncode != 0 and "expired" in p.stdout + p.stderr
    names = [row[0] for row in security.listing(d)]
    assert names == ["actor-0", "actor-1", "monitor"]


def test_refusals(tmp_path):
    d = str(tmp_path / "sec")
    security.init(d, [], days=5)
    with pytest.raises(LaunchError, match="already holds"):
        security.init(d, [], days=5)
    with pytest.raises(LaunchError, match="before it starts"):
        security.issue(d, "actor-0", not_before=security.parse_time("2026-02-01"),
                       not_after=security.parse_time("2026-01-01"))
    with pytest.raises(LaunchError, match="not a time"):
        security.parse_time("tomorrow")
    os.remove(os.path.join(d, "identity_ca.key"))
    with pytest.raises(LaunchError, match="identity_ca.key"):
        security.issue(d, "actor-0")


def test_a_bench_identity_only_in_a_benchmarks_own_ca(tmp_path, monkeypatch):
    run = str(tmp_path / "run-sec")
    security.init(run, ["actor-0"], days=5)
    with pytest.raises(LaunchError, match="only in a benchmark's own CA"):
        security.issue(run, "bench-0")
    assert not os.path.exists(os.path.join(run, "identities", "bench-0"))
    bench = str(tmp_path / "bench-sec")
    security.init(bench, ["bench-0", "replay-0"], days=5, bench=True)  # the control
    assert os.path.exists(os.path.join(bench, "identities", "bench-0", "cert.pem"))
    assert os.path.exists(os.path.join(bench, security.BENCHMARK_CA))
    # No run starts on a benchmark's CA; on its own it does (identities present).
    for d, refused in ((bench, True), (run, False)):
        cfg = {"dds": {"security": {"enabled": True, "dir": d}}}
        monkeypatch.setattr(security, "run_tool", lambda *a, **k: subprocess.CompletedProcess(
            a, 0, stdout=__import__("json").dumps(cfg), stderr=""))
        procs = [{"role": "actor", "id": 0}] if not refused else [{"role": "replay", "id": 0}]
        if refused:
            with pytest.raises(LaunchError, match="is a benchmark's CA"):
                security.check_identities("run.pbtxt", procs)
        else:
            security.check_identities("run.pbtxt", procs)


def test_only_a_single_lifes_actor_publishes_life_transitions():
    subject, nb, na = "CN=actor-0,O=mtqwale", "2026-01-01T00:00:00", "2027-01-01T00:00:00"
    training = grants(security.permissions_xml("actor-0", subject, nb, na), "publish")
    life = grants(security.permissions_xml("actor-0", subject, nb, na, life=True), "publish")
    assert "mtq/life_transitions" not in training
    assert life == training | {"mtq/life_transitions"}
    assert "mtq/life_transitions" in security.ROLE_TOPICS["discriminator"][1]
    with pytest.raises(LaunchError, match="only an actor"):
        security.permissions_xml("replay-0", "CN=replay-0,O=mtqwale", nb, na, life=True)


def test_the_governance_protects_what_docs_security_says():
    import xml.etree.ElementTree as ET
    root = ET.fromstring(security.governance_xml())
    rule = root.find("domain_access_rules/domain_rule")
    text = lambda path: rule.find(path).text.strip()
    assert text("allow_unauthenticated_participants") == "false"
    assert text("enable_join_access_control") == "true"
    assert text("discovery_protection_kind") == "ENCRYPT"
    assert text("liveliness_protection_kind") == "ENCRYPT"
    assert text("rtps_protection_kind") == "SIGN"
    topics = {t.find("topic_expression").text: t for t in rule.findall("topic_access_rules/topic_rule")}
    # The first rule that matches wins: mtq/ topics before the catch-all.
    assert list(topics) == ["mtq/*", "*"]
    mtq = topics["mtq/*"]
    assert mtq.find("data_protection_kind").text == "ENCRYPT"
    assert mtq.find("metadata_protection_kind").text == "SIGN"
    for t in topics.values():
        assert t.find("enable_read_access_control").text == "true"
        assert t.find("enable_write_access_control").text == "true"


def test_kubernetes_secrets_hold_every_identity_and_no_ca_key(tmp_path):
    import base64
    d = str(tmp_path / "sec")
    security.init(d, ["actor-0", "actor-1", "replay-0", "monitor"], days=5)
    secrets = {s["metadata"]["name"]: s for s in security.k8s_secrets(d)}
    assert set(secrets) == {"mtq-security", "mtq-identity-actor-0", "mtq-identity-actor-1",
                            "mtq-identity-replay-0", "mtq-identity-monitor"}  # each its own
    for i in (0, 1):
        assert set(secrets["mtq-identity-actor-%d" % i]["data"]) == {
            "actor-%d.%s" % (i, f) for f in ("cert.pem", "key.pem", "permissions.p7s")}
    assert set(secrets["mtq-security"]["data"]) == {"identity_ca.pem", "permissions_ca.pem",
                                                    "governance.p7s", "identity_crl.pem"}
    with open(os.path.join(d, "identities", "replay-0", "key.pem"), "rb") as f:
        assert base64.b64decode(secrets["mtq-identity-replay-0"]["data"]["replay-0.key.pem"]) == \
            f.read()
    for name in ("identity_ca.key", "permissions_ca.key"):  # the control: they are in the folder
        assert os.path.exists(os.path.join(d, name))
        with open(os.path.join(d, name), "rb") as f:
            key = base64.b64encode(f.read()).decode()
        assert not [s for s in secrets.values() if key in s["data"].values()]


def test_the_cas_keys_can_live_apart_and_issue_from_there(tmp_path):
    d, keys = str(tmp_path / "sec"), str(tmp_path / "keys")
    security.init(d, ["actor-0"], days=5, ca_dir=keys)
    for f in ("identity_ca.key", "permissions_ca.key"):
        assert os.path.exists(os.path.join(keys, f))
        assert not os.path.exists(os.path.join(d, f))
    assert oct(os.stat(keys).st_mode & 0o777) == "0o700"
    assert not os.path.exists(os.path.join(d, "ca")), "openssl's database beside the keys"
    security.issue(d, "actor-1", days=5, ca_dir=keys)
    ca = os.path.join(d, "identity_ca.pem")
    for who in ("actor-0", "actor-1"):
        p = openssl("verify", "-CAfile", ca, os.path.join(d, "identities", who, "cert.pem"))
        assert p.returncode == 0, p.stderr
    with pytest.raises(LaunchError, match="identity_ca.key"):  # the control: d holds no key
        security.issue(d, "actor-2", days=5)


def test_revoke_puts_the_certificate_into_the_crl_and_only_it(tmp_path):
    d = str(tmp_path / "sec")
    security.init(d, ["actor-0", "actor-1"], days=5)
    ca, crl = os.path.join(d, "identity_ca.pem"), os.path.join(d, "identity_crl.pem")
    cert = {w: os.path.join(d, "identities", w, "cert.pem") for w in ("actor-0", "actor-1")}

    def verify(who):
        return openssl("verify", "-crl_check", "-CAfile", ca, "-CRLfile", crl, cert[who])

    assert verify("actor-0").returncode == 0, "an empty list from init"
    security.revoke(d, "actor-0", days=5)
    p = verify("actor-0")
    assert p.returncode != 0 and "revoked" in (p.stdout + p.stderr), p.stdout + p.stderr
    assert verify("actor-1").returncode == 0, verify("actor-1").stderr  # the control
    assert openssl("crl", "-in", crl, "-noout", "-CAfile", ca).returncode == 0
    with pytest.raises(LaunchError, match="no identity actor-7"):
        security.revoke(d, "actor-7")


def test_a_run_without_security_gets_its_own_ca(tmp_path, monkeypatch):
    run = str(tmp_path / "run")
    os.makedirs(run)
    config = str(tmp_path / "c.pbtxt")
    calls = []

    def run_tool(*argv, capture=False):
        calls.append(argv)
        out = "# secured\n" if "secured" in argv else '{"actor": {}}'
        return subprocess.CompletedProcess(argv, 0, stdout=out, stderr="")

    monkeypatch.setattr(security, "run_tool", run_tool)
    layout = {"secured": False, "insecure_network": False,
              "process": [{"role": "replay", "id": 0}, {"role": "actor", "id": 0}]}
    assert security.run_security_text(config, run, layout) == "# secured\n"
    d, keys = os.path.join(run, "security"), run + ".ca"
    assert sorted(os.listdir(os.path.join(d, "identities"))) == [
        "actor-0", "monitor", "operator", "replay-0"]
    assert os.path.exists(os.path.join(keys, "identity_ca.key"))
    assert [a for a in calls[-1] if a.startswith("/")] == [config, os.path.abspath(d)]
    # A later start of a grown layout: the new identity issued, the CA kept.
    ca = open(os.path.join(d, "identity_ca.pem")).read()
    layout["process"].append({"role": "actor", "id": 1})
    security.run_security_text(config, run, layout)
    assert os.path.exists(os.path.join(d, "identities", "actor-1", "cert.pem"))
    assert open(os.path.join(d, "identity_ca.pem")).read() == ca
    # The config says what it wants: nothing made.
    for said in ("secured", "insecure_network"):
        other = str(tmp_path / ("run-" + said))
        assert security.run_security_text(config, other, dict(layout, **{said: True})) is None
        assert not os.path.exists(os.path.join(other, "security"))
