"""Single lives on a real Slurm: a one-host cluster from Debian's slurm-wlm
and munge (a slurm.conf written for this host, munged, slurmctld and slurmd
started here and stopped at the end), a job array of shards submitted by
`launch/mtq single-life --slurm`, one array task cancelled mid-shard
(scancel) and requeued (scontrol requeue): every life's row is there once.

Needs root (slurmd runs the jobs as their user, munged a key of its own) and
the packages, which .ci/run installs; without them the test fails, naming
what is missing, unless MTQ_ALLOW_NO_SLURM=1 says this machine cannot have
them (then it skips with that reason)."""
import json
import os
import pathlib
import shutil
import socket
import subprocess
import tempfile

import pytest

from conftest import MTQ, REPO, wait_until

NEEDED = ["munged", "slurmctld", "slurmd", "sbatch", "squeue", "scancel", "scontrol"]


def missing():
    if os.geteuid() != 0:
        return "not root (slurmd and munged need it)"
    gone = [b for b in NEEDED if shutil.which(b) is None and
            not os.path.exists("/usr/sbin/" + b)]
    if gone:
        return "missing %s (Debian: slurm-wlm munge)" % ", ".join(gone)
    if not os.path.exists("/etc/munge/munge.key"):
        return "no /etc/munge/munge.key (the munge package makes it)"
    return None


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def slurm(tmp_path):
    why = missing()
    if why:
        if os.environ.get("MTQ_ALLOW_NO_SLURM") == "1":
            pytest.skip("Slurm cannot start here: " + why)
        pytest.fail("Slurm cannot start: " + why + " (set MTQ_ALLOW_NO_SLURM=1 where it "
                    "cannot be installed)")
    # Not under pytest's tmp_path (mode 0700): munged runs as its own user.
    d = pathlib.Path(tempfile.mkdtemp(prefix="mtq-slurm-"))
    os.chmod(d, 0o755)
    for sub in ("state", "spool", "log", "munge"):
        (d / sub).mkdir()
    shutil.chown(d / "munge", "munge", "munge")
    host = socket.gethostname().split(".")[0]
    sock = d / "munge" / "munge.socket"
    conf = d / "slurm.conf"
    conf.write_text("\n".join([
        "ClusterName=mtqtest%d" % os.getpid(), "SlurmctldHost=" + host,
        "SlurmUser=root", "SlurmdUser=root", "AuthType=auth/munge",
        "AuthInfo=socket=%s" % sock,
        "SlurmctldPort=%d" % free_port(), "SlurmdPort=%d" % free_port(),
        "StateSaveLocation=%s/state" % d, "SlurmdSpoolDir=%s/spool" % d,
        "SlurmctldPidFile=%s/slurmctld.pid" % d, "SlurmdPidFile=%s/slurmd.pid" % d,
        "SlurmctldLogFile=%s/log/slurmctld.log" % d, "SlurmdLogFile=%s/log/slurmd.log" % d,
        "ProctrackType=proctrack/linuxproc", "TaskPlugin=task/none",
        "JobAcctGatherType=jobacct_gather/none", "AccountingStorageType=accounting_storage/none",
        "MpiDefault=none", "SchedulerType=sched/backfill", "SelectType=select/cons_tres",
        "SelectTypeParameters=CR_Core", "ReturnToService=2",
        "NodeName=%s CPUs=%d State=UNKNOWN" % (host, os.cpu_count()),
        "PartitionName=debug Nodes=%s Default=YES MaxTime=INFINITE State=UP" % host]) + "\n")
    env = dict(os.environ, SLURM_CONF=str(conf))
    started = []
    try:
        subprocess.run(["runuser", "-u", "munge", "--", "munged", "--socket=%s" % sock,
                        "--pid-file=%s/munge/munged.pid" % d, "--log-file=%s/munge/munged.log" % d,
                        "--seed-file=%s/munge/seed" % d, "--key-file=/etc/munge/munge.key"],
                       check=True, env=env)
        started.append(d / "munge" / "munged.pid")
        subprocess.run(["slurmctld", "-i"], check=True, env=env)
        started.append(d / "slurmctld.pid")
        subprocess.run(["slurmd"], check=True, env=env)
        started.append(d / "slurmd.pid")
        ok = wait_until(lambda: "idle" in subprocess.run(
            ["sinfo", "-h", "-o", "%T"], capture_output=True, text=True, env=env).stdout, 30, 0.2)
        assert ok, (d / "log" / "slurmctld.log").read_text()[-2000:]
        yield env
    finally:
        for pid_file in reversed(started):
            try:
                pid = int(pid_file.read_text().split()[0])
                os.kill(pid, 15)
                wait_until(lambda: not os.path.exists("/proc/%d" % pid), 10, 0.1)
            except (OSError, ValueError):
                pass
        shutil.rmtree(d, ignore_errors=True)


def rows_by_key(run):
    keys = []
    for name in sorted(os.listdir(os.path.join(run, "results"))):
        with open(os.path.join(run, "results", name)) as f:
            keys += ["%s|%s|%s" % (r["task"], r["seed"], r["masking"])
                     for r in map(json.loads, f)]
    return keys


def test_a_job_array_of_shards_cancelled_and_requeued_has_every_row_once(slurm, tmp_path):
    run = str(tmp_path / "run")
    os.makedirs(run)
    os.chmod(tmp_path, 0o755)
    # Goal hidden, the frozen prior fails every life: each runs its full 30,000
    # steps (about 2 s), so a shard of three lives is still running when cancelled.
    argv = [MTQ, "single-life", os.path.join(REPO, "deploy", "configs", "hard_lives.pbtxt"),
            "--run-dir", run, "--tasks", "push,drawer-open,window-close", "--trials", "3",
            "--max-steps", "30000", "--methods", "mt-sac-frozen", "--masking", "on",
            "--slurm", "3", "--log-level", "warn"]
    p = subprocess.run(argv, capture_output=True, text=True, env=slurm, timeout=60)
    assert p.returncode == 0, p.stdout + p.stderr
    with open(os.path.join(run, "slurm.json")) as f:
        job = json.load(f)["job"]
    assert "submitted 3 shards as Slurm job %s" % job in p.stdout

    shard1 = os.path.join(run, "results", "lives-1-of-3.jsonl")
    assert wait_until(lambda: os.path.exists(shard1) and open(shard1).read().count("\n") >= 1,
                      120, 0.2), subprocess.run(["squeue", "-r"], capture_output=True, text=True,
                                           env=slurm).stdout
    subprocess.run(["scancel", "%s_1" % job], check=True, env=slurm)
    assert wait_until(lambda: "%s_1 " % job not in subprocess.run(
        ["squeue", "-h", "-r", "-o", "%i "], capture_output=True, text=True,
        env=slurm).stdout, 30, 0.2)
    cut = open(shard1).read().count("\n")
    assert cut < 3, "shard 1 finished before it was cancelled: no test of the requeue"
    status = subprocess.run([MTQ, "lives-status", run], capture_output=True, text=True,
                            env=slurm).stdout
    assert "slurm job %s, 3 shards" % job in status
    subprocess.run(["scontrol", "requeue", "%s_1" % job], check=True, env=slurm)

    def done():
        return len(rows_by_key(run)) >= 9 and not subprocess.run(
            ["squeue", "-h", "-r", "-j", job], capture_output=True, text=True,
            env=slurm).stdout.strip()
    assert wait_until(done, 240, 0.5), subprocess.run([MTQ, "lives-status", run],
                                                 capture_output=True, text=True,
                                                 env=slurm).stdout
    keys = rows_by_key(run)
    want = sorted("%s|%d|on" % (t, 100000 + i) for t in ("push", "drawer-open", "window-close")
                  for i in range(3))
    assert sorted(keys) == want  # each life once: the requeued shard skipped its rows
    out = open(os.path.join(run, "logs", "slurm-%s_1.out" % job)).read()
    assert "restart 1" in out and "already in" in out
    status = subprocess.run([MTQ, "lives-status", run], capture_output=True, text=True,
                            env=slurm).stdout
    assert "shard 1/3: ended      3 rows" in status, status


def test_the_hard_life_benchmark_as_dependent_arrays(slurm, tmp_path):
    """hard-lives --slurm: the screen's array, the task that writes the
    hard-life file after it, the lives' array after that; the lives run are
    exactly the screen's failures."""
    run = str(tmp_path / "run")
    hard = str(tmp_path / "hard.jsonl")
    argv = [MTQ, "hard-lives", "--run-dir", run, "--hard-lives", hard, "--tasks", "push",
            "--trials", "6", "--max-steps", "400", "--methods", "mt-sac-finetune",
            "--slurm", "2", "--log-level", "warn"]
    p = subprocess.run(argv, capture_output=True, text=True, env=slurm, timeout=60)
    assert p.returncode == 0, p.stdout + p.stderr
    with open(os.path.join(run, "slurm.json")) as f:
        meta = json.load(f)
    assert meta["screen_job"] != meta["hard_lives_job"] != meta["job"]
    assert "after the screen" in p.stdout

    def ended():
        return not subprocess.run(["squeue", "-h", "-r"], capture_output=True, text=True,
                                  env=slurm).stdout.strip()
    assert wait_until(ended, 240, 0.5)
    status = subprocess.run([MTQ, "lives-status", run], capture_output=True, text=True,
                            env=slurm).stdout
    with open(hard) as f:
        lines = [json.loads(l) for l in f]
    assert lines[0]["screened"] == {"push": 6}, status
    failed = {l["seed"] for l in lines[1:]}
    assert len(failed) == lines[0]["failed"]["push"]
    assert 0 < len(failed) < 6  # both outcomes: the lives are the failures, not all or none
    assert os.path.exists(os.path.join(run, "hard_lives.jsonl"))
    rows = []
    for name in os.listdir(os.path.join(run, "results")):
        with open(os.path.join(run, "results", name)) as f:
            rows += [json.loads(l) for l in f]
    assert sorted(r["seed"] for r in rows if r["method"] == "mt-sac-frozen") == \
        [100000 + i for i in range(6)]
    assert sorted(r["seed"] for r in rows if r["method"] == "mt-sac-finetune") == sorted(failed)
    assert "slurm screen %s: ended" % meta["screen_job"] in status
