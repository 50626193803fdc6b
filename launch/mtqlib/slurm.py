"""Single lives on a Slurm cluster: one job array, one array task per shard
of the plan (deploy/slurm/lives.sbatch runs `mtq-single-life --shard I/N`),
rows into the run folder on the shared file system; the progress of a run's
shards and of its array."""
import glob
import json
import os
import re
import shutil
import subprocess

from . import jsonl
from .errors import LaunchError
from .paths import ROOT

SBATCH_SCRIPT = os.path.join(ROOT, "deploy", "slurm", "lives.sbatch")


def sbatch(cmd):
    """Runs sbatch --parsable ...; the job id."""
    if shutil.which("sbatch") is None:
        raise LaunchError("--slurm: no sbatch on PATH (Debian: slurm-client)")
    p = subprocess.run(["sbatch", "--parsable"] + cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise LaunchError("sbatch failed: " + (p.stderr.strip() or p.stdout.strip()))
    job = p.stdout.strip().split(";")[0]
    if not job.isdigit():
        raise LaunchError("sbatch said %r, not a job id" % p.stdout.strip())
    return job


def submit_lives(argv, run_dir, shards, parallel=0, after=None):
    """sbatch the array of `shards` tasks running mtq-single-life `argv`
    (at most `parallel` at once when > 0; once job `after` has ended well);
    its job id, also written to RUN/slurm.json."""
    if shards < 1:
        raise LaunchError("--slurm: the number of shards must be >= 1", 2)
    logs = os.path.join(run_dir, "logs")
    os.makedirs(logs, exist_ok=True)
    array = "0-%d" % (shards - 1) + ("%%%d" % parallel if parallel > 0 else "")
    cmd = ["--array=" + array, "--export=ALL,MTQ_ROOT=%s,MTQ_SHARDS=%d" % (ROOT, shards),
           "--output=" + os.path.join(logs, "slurm-%A_%a.out"), "--chdir=" + run_dir]
    if after:
        cmd.append("--dependency=afterok:" + after)
    job = sbatch(cmd + [SBATCH_SCRIPT] + list(argv))
    record(run_dir, {"job": job, "shards": shards, "argv": list(argv)})
    return job


def submit_after(command, run_dir, after, name):
    """sbatch one task running the shell `command` once job `after` has ended
    well; its job id."""
    return sbatch(["--dependency=afterok:" + after, "--job-name=" + name, "--chdir=" + run_dir,
                   "--output=" + os.path.join(run_dir, "logs", "slurm-%j.out"),
                   "--wrap=" + command])


def load(run_dir):
    """RUN/slurm.json ({} when the run was never submitted)."""
    path = os.path.join(run_dir, "slurm.json")
    if not os.path.exists(path):
        return {}
    with open(path) as f:
        return json.load(f)


def record(run_dir, fields):
    """RUN/slurm.json updated with `fields`."""
    meta = load(run_dir)
    meta.update(fields)
    with open(os.path.join(run_dir, "slurm.json"), "w") as f:
        json.dump(meta, f)


def array_states(job):
    """{array index: state} of the job's tasks Slurm still knows (squeue)."""
    p = subprocess.run(["squeue", "-h", "-r", "-j", str(job), "-o", "%i %T"],
                       capture_output=True, text=True)
    states = {}
    for line in p.stdout.splitlines():
        m = re.match(r"\s*\d+(?:_(\d+))?\s+(\S+)", line)
        if m:
            states[int(m.group(1) or 0)] = m.group(2)
    return states


def shard_rows(run_dir):
    """{file name: rows} of RUN/results/lives*.jsonl."""
    out = {}
    for path in sorted(glob.glob(os.path.join(run_dir, "results", "lives*.jsonl"))):
        out[os.path.basename(path)] = sum(1 for _ in jsonl.rows(path))
    return out


def cmd_lives_status(args):
    """The rows each shard has written and, for a run submitted to Slurm, the
    state of each array task (squeue: PENDING, RUNNING, ...; a task Slurm no
    longer lists has ended)."""
    run_dir = os.path.abspath(args.run_dir)
    rows = shard_rows(run_dir)
    m = load(run_dir)
    states, job, shards = {}, m.get("job"), m.get("shards", 0)
    if job is not None and shutil.which("squeue"):
        states = array_states(job)
    print("%s: %d rows" % (run_dir, sum(rows.values())))
    for step in ("screen_job", "hard_lives_job"):
        if m.get(step):
            left = array_states(m[step]) if shutil.which("squeue") else {}
            print("slurm %s %s: %s" % (step.replace("_job", "").replace("_", "-"), m[step],
                                      ", ".join(sorted(set(left.values()))) or "ended"))
    if job is not None:
        print("slurm job %s, %d shards" % (job, shards))
        for i in range(shards):
            name = "lives-%d-of-%d.jsonl" % (i, shards) if shards > 1 else "lives.jsonl"
            print("  shard %d/%d: %-10s %d rows" % (i, shards, states.get(i, "ended"),
                                                   rows.pop(name, 0)))
    for name, n in rows.items():
        print("  %s: %d rows" % (name, n))
    return 0
