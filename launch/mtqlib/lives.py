"""Single lives: the key of a life, the rows of results/lives.jsonl, lives as
DDS clusters (distributed) or in mtq-single-life (lockstep), the protocol and
the report."""
import glob
import json
import os
import shlex
import shutil
import subprocess
import sys
import time

from . import jsonl
from . import slurm as slurm_jobs
from .cluster import down, live_processes, up
from .errors import LaunchError
from .paths import ROOT, binary, private_dir
from .processes import alive, python_with, raise_on_sigterm, run_tool


SEED_NOVELTY = "layout"  # tasks::kSeedNovelty: rows without a "novelty" are the seed's


def life_key(row):
    """The key of a single life, "task|method|masking|seed", with "|novelty"
    when that is not the seed's layout novelty, "|disc" for a
    discriminator-only reward and "|saltN" for a frozen life on action stream
    N: the one that mtq-single-life
    (storage::ResultKey) gives each life of its plan, computed from a results
    row (a missing field counts as "")."""
    key = "|".join([row.get("task", ""), row.get("method", ""), row.get("masking", ""),
                    str(row.get("seed", ""))])
    novelty = row.get("novelty") or SEED_NOVELTY  # "" is the seed's too, as in storage::ResultKey
    if novelty != SEED_NOVELTY:
        key += "|" + novelty
    # A discriminator-only life is another experiment (storage::RewardKeySuffix).
    if row.get("reward") == "disc":
        key += "|disc"
    # So is a frozen life on another action stream (storage::SaltKeySuffix).
    salt = row.get("action_salt") or 0
    return key + "|salt%d" % salt if salt else key


def life_row(run_dir, key):
    """The row the life's actor wrote to its own results file, or None (the
    last of its rows when there are several)."""
    path = os.path.join(run_dir, "results", "lives.jsonl")
    row = None
    if os.path.exists(path):
        for r in jsonl.rows(path):
            if life_key(r) == key:
                row = r
    return row


def run_distributed_life(life, results, log_level, timeout, insecure=False):
    """One life as a DDS cluster (replay, learner, [discriminator], actor): up,
    wait for the actor to finish its life, append its row to `results`, down.

    A life whose actor wrote its row before an interruption (in the teardown,
    before the append) is kept, not rerun: a distributed life does not repeat.
    Otherwise the life's folder is started afresh: a half-run life must not
    resume (its learner checkpoint is no longer the prior)."""
    run_dir = life["run_dir"]
    if live_processes(run_dir):  # an interrupted launcher's cluster
        down(run_dir)
    row = life_row(run_dir, life["key"])
    if row is None:
        if os.path.exists(run_dir):
            shutil.rmtree(run_dir)
        t0 = time.time()
        try:
            run_dir, state = up(life["config"], run_dir, log_level=log_level, wait=False,
                                insecure=insecure)
            actor = [p for p in state["processes"] if p["role"] == "actor"][0]
            while alive(actor["pid"]):
                dead = [p for p in state["processes"]
                        if p["role"] != "actor" and not alive(p["pid"])]
                if dead:
                    raise RuntimeError("%s:%d died; see %s/logs/" % (
                        dead[0]["role"], dead[0]["id"], run_dir))
                if time.time() - t0 > timeout:
                    raise RuntimeError("life did not end in %.0f s" % timeout)
                time.sleep(0.5)
        finally:
            if os.path.exists(os.path.join(run_dir, "cluster.json")):
                down(run_dir)
        row = life_row(run_dir, life["key"])
    if row is None:
        raise RuntimeError("the actor wrote no result row for %s; see %s/logs/actor-0.log" % (
            life["key"], run_dir))
    row = dict(row, mode="distributed")
    # The actor cannot know the updates; the metrics files (every 100 SAC / 50 D updates) do.
    for key, name, field in (("sac_updates", "learner-0.jsonl", "updates_since_start"),
                             ("disc_updates", "discriminator-0.jsonl", "updates")):
        mpath = os.path.join(run_dir, "metrics", name)
        if os.path.exists(mpath):
            with open(mpath) as f:
                vals = [json.loads(l).get(field, 0) for l in f if l.strip()]
            row[key] = vals[-1] if vals else 0
    with open(results, "a") as f:
        f.write(json.dumps(row, separators=(",", ":")) + "\n")
    return row


def default_jobs():
    """The cores this process may run on."""
    return len(os.sched_getaffinity(0))


def run_lockstep_lives(argv, jobs=1):
    """mtq-single-life in the foreground; interrupted, it is stopped with us
    (its unfinished life is redone on the rerun: a lockstep life repeats).

    jobs > 1: as many processes, shard i of jobs each (`--shard i/jobs`, rows
    to results/lives-i-of-jobs.jsonl), each pinned to a core of its own and
    single-threaded, then one unsharded pass, which finds every life done
    (a screen writes its hard-life file there)."""
    if jobs > 1:
        cpus = sorted(os.sched_getaffinity(0))
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1",
                   BLIS_NUM_THREADS="1")
        procs = []
        try:
            for i in range(jobs):
                core = cpus[i % len(cpus)]
                procs.append(subprocess.Popen(
                    [binary("mtq-single-life")] + list(argv) + ["--shard", "%d/%d" % (i, jobs),
                                                                "--id", str(i)],
                    env=env, preexec_fn=lambda c=core: os.sched_setaffinity(0, {c})))
            rcs = [p.wait() for p in procs]
        except KeyboardInterrupt:
            for p in procs:
                if p.poll() is None:
                    p.terminate()
            for p in procs:
                p.wait()
            raise LaunchError("interrupted")
        failed = [(i, rc) for i, rc in enumerate(rcs) if rc != 0]
        if failed:
            i, rc = failed[0]
            raise LaunchError("shard %d/%d of mtq-single-life exited %d (its log: "
                              "RUN/logs/single-life-%d.log)" % (i, jobs, rc, i), rc)
    try:
        rc = run_tool("mtq-single-life", *argv).returncode
    except KeyboardInterrupt:
        raise LaunchError("interrupted")
    if rc != 0:
        raise LaunchError(None, rc)  # mtq-single-life said why


def run_report(run_dir):
    """launch/report.py RUN, in a python3 with matplotlib and markdown; its exit status."""
    return subprocess.call([report_python(), os.path.join(ROOT, "launch", "report.py"), run_dir])


def report_python():
    return python_with(["matplotlib", "markdown"], "python3-matplotlib python3-markdown")


def cmd_single_life(args):
    return single_life(**{k: v for k, v in vars(args).items() if k != "cmd"})


def single_life(config, run_dir=None, masking="both", tasks=None, trials=None, max_steps=None,
                methods=None, prior_dir=None, novelty=None, distributed=False, life_timeout=7200,
                lives=None, per_task=None, shard=None, jobs=0, slurm=None, slurm_parallel=0,
                no_report=False, log_level="info", insecure=False):
    """Single lives of every task x trial x method x masking (resumable), then the report."""
    run_dir = private_dir(os.path.abspath(run_dir or os.path.join(ROOT, "runs", "single-life")))
    # A SIGTERM that killed only this launcher would leave mtq-single-life (or
    # a life's cluster) running beside the rerun: unwind instead.
    raise_on_sigterm()
    argv = ["--config", os.path.abspath(config), "--run-dir", run_dir,
            "--masking", masking, "--log-level", log_level]
    for flag, value in (("--tasks", tasks), ("--trials", trials),
                        ("--max-steps", max_steps), ("--methods", methods),
                        ("--prior-dir", prior_dir),
                        ("--novelty", novelty),
                        ("--lives", lives and os.path.abspath(lives)),
                        ("--per-task", per_task),
                        ("--shard", shard)):
        if value:
            argv += [flag, str(value)]
    if slurm and (distributed or
                                         shard):
        raise LaunchError("--slurm submits shards of lockstep lives: not with --distributed "
                          "or --shard", 2)
    jobs = jobs or default_jobs()
    if shard:
        if jobs not in (None, 0, 1):
            raise LaunchError("--shard runs one shard: not with --jobs", 2)
        jobs = 1
    if distributed:
        p = run_tool("mtq-single-life", *(argv + ["--plan-distributed"]), capture=True)
        if p.returncode != 0:
            sys.stderr.write(p.stderr)
            raise LaunchError(None, p.returncode)
        plan = [json.loads(l) for l in p.stdout.splitlines() if l.startswith("{")]
        lives = [x for x in plan if "key" in x]
        lockstep = sorted({x["lockstep_method"] for x in plan if "lockstep_method" in x})
        results = os.path.join(run_dir, "results", "lives.jsonl")
        os.makedirs(os.path.dirname(results), exist_ok=True)
        print("mtq: %d distributed lives to run" % len(lives))
        for i, life in enumerate(lives):
            try:
                row = run_distributed_life(life, results, log_level, life_timeout, insecure)
            except (RuntimeError, KeyboardInterrupt) as e:
                raise LaunchError("%s: %s" % (
                    life["key"], e if isinstance(e, RuntimeError) else "interrupted"))
            print("[%d/%d] %s: %s (%.0f s)" % (
                i + 1, len(lives), life["key"],
                "success after %d steps" % row["steps"] if row["success"]
                else "no success in %d steps" % row["steps"], row["wall_s"]), flush=True)
        # Methods that do not learn have no distributed mode: they run lockstep
        # (the same life either way), into the same results file.
        argv_l = [a for a in argv]
        if "--methods" in argv_l:
            k = argv_l.index("--methods")
            del argv_l[k:k + 2]
        if lockstep:
            run_lockstep_lives(argv_l + ["--methods", ",".join(lockstep)])
    elif slurm:
        job = slurm_jobs.submit_lives(argv, run_dir, slurm, slurm_parallel)
        print("mtq: submitted %d shards as Slurm job %s; `launch/mtq lives-status %s` shows "
              "them, `launch/mtq report %s` reads their rows" % (slurm, job, run_dir,
                                                                 run_dir))
        return 0
    else:
        run_lockstep_lives(argv, jobs)
    if not no_report:
        return run_report(run_dir)


def hard_lives_name(masking):
    """The hard-life file of a screen beside its prior: one per masking, since
    the frozen prior fails other lives with the goal hidden."""
    return "hard_lives.jsonl" if masking == "off" else "hard_lives-masking-%s.jsonl" % masking


def cmd_hard_lives(args):
    """The hard-life benchmark of a prior: the screen (the frozen prior over
    --trials candidate layouts per task; the ones it fails within the life's
    budget go to the hard-life file), then every method on exactly those
    lives, then the report. Both parts resume; --jobs runs them on every core."""
    run_dir = private_dir(os.path.abspath(args.run_dir))
    raise_on_sigterm()
    prior_dir = os.path.abspath(args.prior_dir)
    hard = os.path.abspath(args.hard_lives or os.path.join(prior_dir, hard_lives_name(args.masking)))
    base = ["--config", os.path.abspath(args.config), "--run-dir", run_dir,
            "--prior-dir", prior_dir, "--masking", args.masking, "--log-level", args.log_level]
    if args.tasks:
        base += ["--tasks", args.tasks]
    if args.disc_only:
        base += ["--disc-only"]
    jobs = args.jobs or default_jobs()
    if getattr(args, "slurm", None):
        return submit_hard_lives(args, base, hard, run_dir)
    if os.path.exists(hard) and not args.rescreen:
        print("mtq: hard lives: %s exists; not screening again (--rescreen does)" % hard,
              flush=True)
    else:
        print("mtq: hard lives: screening %s candidates per task on %d cores" % (
            args.trials or "the config's", jobs), flush=True)
        run_lockstep_lives(screen_argv(args, base, hard), jobs)
    # The run's copy: the report restricts its tables to these lives.
    shutil.copyfile(hard, os.path.join(run_dir, "hard_lives.jsonl"))
    if args.screen_only:
        return 0
    print("mtq: hard lives: the lives of %s" % hard, flush=True)
    run_lockstep_lives(lives_argv(args, base, hard), jobs)
    if not args.no_report:
        return run_report(run_dir)


def screen_argv(args, base, hard):
    argv = base + ["--screen", "--hard-lives", hard]
    if args.trials:
        argv += ["--trials", str(args.trials)]
    if args.max_steps:
        argv += ["--max-steps", str(args.max_steps)]
    return argv


def lives_argv(args, base, hard):
    argv = base + ["--lives", hard]
    if args.per_task:
        argv += ["--per-task", str(args.per_task)]
    if args.methods:
        argv += ["--methods", args.methods]
    return argv


def submit_hard_lives(args, base, hard, run_dir):
    """The hard-life benchmark on Slurm: the screen as an array of shards, one
    task that writes the hard-life file once they all ended well, then the
    lives as an array after it (sbatch --dependency=afterok); with the file
    already there, the lives alone."""
    after = None
    if not os.path.exists(hard) or args.rescreen:
        screen = screen_argv(args, base, hard)
        after = slurm_jobs.submit_lives(screen, run_dir, args.slurm, args.slurm_parallel)
        write = " ".join(shlex.quote(a) for a in [binary("mtq-single-life")] + screen)
        after = slurm_jobs.submit_after(write + " && cp %s %s" % (
            shlex.quote(hard), shlex.quote(os.path.join(run_dir, "hard_lives.jsonl"))),
            run_dir, after, "mtq-hard-lives")
        slurm_jobs.record(run_dir, {"screen_job": slurm_jobs.load(run_dir)["job"],
                               "hard_lives_job": after})
    else:
        shutil.copyfile(hard, os.path.join(run_dir, "hard_lives.jsonl"))
    # The run's own copy: another run's screen may rewrite the one beside the prior.
    job = slurm_jobs.submit_lives(lives_argv(args, base, os.path.join(run_dir, "hard_lives.jsonl")),
                             run_dir, args.slurm, args.slurm_parallel, after=after)
    print("mtq: hard lives: Slurm job %s runs the lives in %d shards%s; `launch/mtq "
          "lives-status %s` shows them" % (job, args.slurm, " after the screen" if after else "",
                                           run_dir))
    return 0


def cmd_merge_lives(args):
    """Rows of several runs (other machines, other shards) into one run's
    results/lives.jsonl, each life once: a row whose key the destination has
    is skipped, and counted as a conflict when its outcome differs (a
    lockstep life is deterministic on one kind of CPU); a row of another
    setup (prior, max_steps, reward_scale) than the destination's is refused.
    Exit code 1 when anything was refused or in conflict, after merging the
    rest."""
    dest = os.path.join(os.path.abspath(args.dest), "results")
    os.makedirs(dest, exist_ok=True)
    have = {}
    for path in sorted(glob.glob(os.path.join(dest, "lives*.jsonl"))):
        for r in jsonl.rows(path):
            have.setdefault(life_key(r), r)
    setup = lambda r: (r.get("prior") or None, r.get("max_steps"), r.get("reward_scale"))
    setups = {setup(r) for r in have.values()}
    added = dup = conflicts = foreign = 0
    out_path = os.path.join(dest, "lives.jsonl")
    with open(out_path, "a+") as out:
        # A row cut by a kill stays a line of its own (as AppendResultLine does).
        out.seek(0, os.SEEK_END)
        if out.tell() > 0:
            out.seek(out.tell() - 1)
            if out.read(1) != "\n":
                out.write("\n")
        for src in args.sources:
            for path in sorted(glob.glob(os.path.join(os.path.abspath(src), "results",
                                                      "lives*.jsonl"))):
                for r in jsonl.rows(path):
                    key = life_key(r)
                    if key in have:
                        dup += 1
                        kept = have[key]
                        if (kept.get("success"), kept.get("steps")) != (r.get("success"),
                                                                        r.get("steps")):
                            conflicts += 1
                            print("mtq: merge: %s: kept %s after %s steps, %s has %s after %s" % (
                                key, kept.get("success"), kept.get("steps"), path,
                                r.get("success"), r.get("steps")))
                        continue
                    if setups and setup(r) not in setups:
                        foreign += 1
                        print("mtq: merge: %s: %s is of prior %s, %s steps, scale %s; the "
                              "destination's are %s" % (key, path, *setup(r), sorted(
                                  setups, key=str)))
                        continue
                    have[key] = r
                    setups.add(setup(r))
                    out.write(json.dumps(r, separators=(",", ":")) + "\n")
                    added += 1
    print("mtq: merge: %d rows added, %d already there (%d with another outcome), %d of "
          "another setup refused" % (added, dup, conflicts, foreign))
    return 1 if conflicts or foreign else 0


def cmd_report(args):
    """The report; with --follow, redrawn every N seconds from the run's files
    as they grow (the learning curves of a run that is still training)."""
    if getattr(args, "follow", None) is None:
        return run_report(args.run_dir)
    if args.follow <= 0:
        raise LaunchError("--follow: seconds must be > 0", 2)
    # report.py follows itself: the signals reach it, and it exits 0 on them.
    sys.stdout.flush()
    python = report_python()
    os.execv(python, [python, os.path.join(ROOT, "launch", "report.py"), args.run_dir,
                      "--follow", "%g" % args.follow])
