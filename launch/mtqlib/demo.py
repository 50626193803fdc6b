"""`mtq demo`: a short MT-SAC pretraining on the seven tasks, the prior export,
an evaluation of the final policy, single lives from the shipped prior on
layouts its frozen policy fails (frozen, fine-tune and MT-QWALE on each) and
the report (what pretraining reached, what each method did in the lives,
learning curves, survival, end-effector paths) in the run folder."""
import glob
import os
import re
import sys
import time

from . import jsonl
from .cluster import down, load_state, status_snapshot, up
from .errors import LaunchError
from .lives import default_jobs, hard_lives_name, run_lockstep_lives, run_report
from .paths import ROOT
from .processes import alive, raise_on_sigterm, run_tool


def progress_line(snap):
    by_role = {}
    for s in snap:
        by_role.setdefault(s["role"], []).append(s.get("counters", {}))
    learner = (by_role.get("learner") or [{}])[0]
    replay = (by_role.get("replay") or [{}])[0]
    steps = sum(c.get("env_steps", 0) for c in by_role.get("actor", []))
    return "updates %6d  policy v%-4d  replay %7d  env steps %7d  updates/s %5.0f" % (
        learner.get("update_step", 0), learner.get("policy_version", 0),
        replay.get("online_size", 0), steps, learner.get("updates_per_s", 0))


def success_so_far(per_task):
    """One line: the evaluation episodes' successes so far per task (episode_success)."""
    if not per_task:
        return "success so far: (no evaluation episode yet)"
    return "success so far: " + "  ".join(
        "%s %d/%d" % (t, sum(v), len(v)) for t, v in sorted(per_task.items()))


def layout_words(config_path):
    """Where the run's evaluation puts the objects (its env.layout and novelty_radius)."""
    with open(config_path) as f:
        text = f.read()
    if re.search(r"\blayout\s*:\s*METAWORLD\b", text):
        return "Meta-World's random layouts (a new one per episode)"
    m = re.search(r"\bnovelty_radius\s*:\s*([0-9.eE+-]+)", text)
    if m and float(m.group(1)) > 0:
        return "layouts moved within %s m" % m.group(1)
    return "the training positions"


def episode_success(run_dir):
    """Per-task success of the evaluation episodes the actors logged (last 5 per task)."""
    per_task = {}
    mdir = os.path.join(run_dir, "metrics")
    for name in sorted(os.listdir(mdir)):
        if not name.startswith("actor-"):
            continue
        for r in jsonl.rows(os.path.join(mdir, name)):
            if r.get("eval"):
                per_task.setdefault(r["task"], []).append(bool(r["success"]))
    return {t: v[-5:] for t, v in per_task.items()}


LIFE_TASKS = "drawer-open,window-close,window-open"  # the first hard life of each


def cmd_demo(args):
    return demo(args.config, args.run_dir, episodes=args.episodes, timeout=args.timeout,
                log_level=args.log_level, keep_per_task=args.keep_per_task,
                life_tasks=args.life_tasks, life_steps=args.life_steps, insecure=args.insecure)


def demo(config, run_dir=None, episodes=3, timeout=1800.0, log_level="info", keep_per_task=0,
         life_tasks=LIFE_TASKS, life_steps=10000, insecure=False):
    """Pretrain MT-SAC on the seven tasks, export the prior (keep_per_task
    transitions a task, 0 = all), evaluate it over `episodes` a task, then
    the single lives (life_steps 0: none)."""
    config = os.path.abspath(config)
    run_dir = os.path.abspath(run_dir or os.path.join(
        ROOT, "runs", "demo-" + time.strftime("%Y%m%d-%H%M%S")))
    raise_on_sigterm()
    t0 = time.time()
    known = {}
    try:
        run_dir, state = up(config, run_dir, log_level=log_level, wait=False, insecure=insecure)
        last = 0
        while True:
            state = load_state(run_dir)
            dead = [p for p in state["processes"] if not alive(p["pid"])]
            if dead:
                raise RuntimeError("%s:%d died; see %s/logs/" % (dead[0]["role"], dead[0]["id"], run_dir))
            snap = status_snapshot(run_dir, wait_ms=5000, expect=len(state["processes"]))
            # A snapshot can miss a busy process: keep its last known status.
            for s in snap:
                known[(s["role"], s["id"])] = s
            if time.time() - last > 10:
                print("[%4.0fs] %s" % (time.time() - t0, progress_line(list(known.values()))),
                      flush=True)
                print("        %s" % success_so_far(episode_success(run_dir)), flush=True)
                last = time.time()
            if any(s["role"] == "learner" and s["state"] == "done" for s in snap):
                break
            if time.time() - t0 > timeout:
                raise RuntimeError("demo did not finish in %.0f s" % timeout)
            time.sleep(1)
        print("mtq: pretraining done in %.0f s; exporting the replay buffer" % (time.time() - t0))
        online = os.path.join(run_dir, "data", "online.mtqd")
        if os.path.exists(online):
            os.remove(online)  # a resumed run's old export must not pass for this one
        cfg = os.path.join(run_dir, "config.pbtxt")
        listeners = sum(1 for p in state["processes"] if p["role"] in ("actor", "replay"))
        if run_tool("mtq-control", "--config", cfg, "--run-dir", os.path.join(run_dir, "tmp"),
                    "--log-level", "warn", "--target", "replay", "--command", "export_prior",
                    "--args", online, "--readers", str(listeners), "--wait-ms", "20000").returncode:
            raise RuntimeError("could not send export_prior to the replay server")
        deadline = time.time() + 60
        while not os.path.exists(online) and time.time() < deadline:
            time.sleep(0.2)
        if not os.path.exists(online):
            raise RuntimeError("replay server did not export %s" % online)
    except BaseException as e:  # anything, a tool that would not start too: no cluster left behind
        if os.path.exists(os.path.join(run_dir, "cluster.json")):
            down(run_dir)
        if isinstance(e, (KeyboardInterrupt, RuntimeError)):
            raise LaunchError(str(e) if isinstance(e, RuntimeError) else "interrupted")
        raise
    down(run_dir)
    p = run_tool("mtq-prior", "--config", cfg, "--run-dir", run_dir, "--log-level", "warn",
                 "--dataset", online, "--out", os.path.join(run_dir, "prior"),
                 "--keep-per-task", str(keep_per_task))
    if p.returncode != 0:
        raise LaunchError("prior export failed")
    print("mtq: prior written to %s/prior (prior.mtqd + checkpoint.bin)" % run_dir)
    acting = episode_success(run_dir)
    if acting:
        print("\nEvaluation episodes logged by the actors during training (last 5 per task):")
        for t, v in sorted(acting.items()):
            print("  %-22s %d/%d" % (t, sum(v), len(v)))
    print("\nFinal policy, deterministic, %d episodes per task at %s:" % (
        episodes, layout_words(cfg)))
    p = run_tool("mtq-eval", "--config", cfg, "--run-dir", run_dir, "--log-level", "warn",
                 "--episodes", str(episodes), capture=True)
    sys.stdout.write(p.stdout)
    with open(os.path.join(run_dir, "eval.txt"), "w") as f:
        f.write(p.stdout)
    if p.returncode != 0:
        sys.stderr.write(p.stderr)
        raise LaunchError("evaluation failed")
    if life_steps > 0:
        lives_from_shipped_prior(life_tasks, life_steps, run_dir)
    print("mtq: demo finished in %.0f s; run folder %s (eval.json, eval.txt, metrics/, prior/%s)" % (
        time.time() - t0, run_dir, ", results/, report/" if life_steps > 0 else ""))


def lives_from_shipped_prior(life_tasks, life_steps, run_dir):
    """The single lives of the demo: the first hard life of each of
    life_tasks in the shipped prior's hard-life file (layouts its frozen
    policy fails within 100,000 steps, objects moved within 0.3 m), up to
    life_steps steps, for MT-SAC frozen (on an action stream the screen
    did not use), fine-tune and MT-QWALE, lockstep on every core, into
    RUN/results; a line each on what happened, then the report of RUN
    (pretraining and the lives) in RUN/report. From the shipped prior, not the
    demo's: two minutes of pretraining make a prior whose hard lives no method
    solves within a demo's budget."""
    prior = os.path.join(ROOT, "deploy", "prior")
    hard = os.path.join(prior, hard_lives_name("off"))
    print("\nSingle lives from the shipped prior (deploy/prior): the first hard life of %s, "
          "layouts its frozen policy fails, each up to %s steps for frozen, fine-tune and "
          "MT-QWALE, each learner learning as it acts:" % (
              ", ".join(life_tasks.split(",")), "{:,}".format(life_steps)), flush=True)
    argv = ["--config", os.path.join(ROOT, "deploy", "configs", "hard_lives.pbtxt"),
            "--run-dir", run_dir, "--prior-dir", prior, "--masking", "off", "--lives", hard,
            "--tasks", life_tasks, "--per-task", "1", "--max-steps", str(life_steps),
            "--methods", "mt-sac-frozen,mt-sac-finetune,mt-qwale", "--frozen-salt", "1",
            "--progress-every", "0", "--log-level", "warn"]
    run_lockstep_lives(argv, default_jobs())
    lives = [r for r in list(jsonl.rows(hard))[1:] if r["task"] in life_tasks.split(",")]
    firsts = {}
    for life in lives:
        firsts.setdefault(life["task"], life)
    for life in firsts.values():
        print("  %s, layout seed %d:" % (life["task"], life["seed"]))
        for line in life_outcomes(run_dir, life, life_steps):
            print("    " + line)
    rc = run_report(run_dir)
    if rc:
        raise LaunchError("the single lives' report failed (exit code %d)" % rc)


def life_outcomes(run_dir, life, max_steps):
    """One line per method on `life` from RUN/results."""
    rows = {}
    for path in sorted(glob.glob(os.path.join(run_dir, "results", "lives*.jsonl"))):
        for r in jsonl.rows(path):
            if (r.get("task"), r.get("seed"), r.get("masking")) == (
                    life["task"], life["seed"], life["masking"]):
                rows.setdefault(r["method"], r)
    lines = []
    for method, name in (("mt-sac-frozen", "frozen"), ("mt-sac-finetune", "fine-tune"),
                         ("mt-qwale", "MT-QWALE")):
        r = rows.get(method)
        if r is None:
            lines.append("%-10s no row (see %s/results)" % (name + ":", run_dir))
        elif r.get("success"):
            lines.append("%-10s success after %s steps" % (name + ":", "{:,}".format(r["steps"])))
        else:
            lines.append("%-10s no success in %s steps" % (name + ":",
                                                           "{:,}".format(r.get("steps", max_steps))))
    return lines
