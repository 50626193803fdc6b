#!/usr/bin/env python3
"""Soak benchmark (not in CI): the full pipeline under SIGKILLs of every role.

  bench/soak.py [--minutes 10] [--kill-every 30] [--settle 30]
                [--config deploy/configs/soak.pbtxt] [--run-dir D] [--seed 1]

Starts the cluster with `launch/mtq up --detach` (replay, learner, two actors,
discriminator; tables small enough to fill), kills one process with SIGKILL
every ~kill-every seconds (jittered; every process in turn, in a shuffled
order, so every role is killed) and restarts it with `launch/mtq restart
ROLE:ID`, polls `launch/mtq status --json` once a second, kills nothing in the
last --settle seconds (a learner restarted just before the end would leave
flow control holding the actors' last batches past their 10 s drain), and at
the end stops the actors cleanly (SIGTERM). It reports against the goals:
  - transitions lost, counted by sequence coverage: every actor incarnation
    numbers its transitions from its own first_seq; the replay server's
    seq_accounting says, per incarnation, which seqs it accepted (evicted
    since or not), rejected, or never received (gaps). Lost = the gaps, plus
    the seqs an incarnation logged or sent (its last seq_end seen, or the one
    its clean stop logged) beyond the newest the server received. Evictions
    are not losses. Goal: 0.
  - learner updates lost per learner kill: the update step the killed learner
    had reached by its metrics (learner-0.jsonl, a row every 100 updates)
    minus the step the restarted one resumed from, never negative. Goal: at
    most one checkpoint interval (learner.checkpoint_every_updates).
  - policy versions monotonic, the learner's and each actor's.
Prints one PASS/FAIL line and writes soak.json and soak.log into the run folder.
"""
import argparse
import json
import os
import random
import re
import signal
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MTQ = os.path.join(ROOT, "launch", "mtq")
STOP_LINE = re.compile(r"stopping after \d+ env steps .* seqs \[(\d+), (\d+)\)")


def mtq(*args, check=True):
    p = subprocess.run([sys.executable, MTQ] + list(args), capture_output=True, text=True,
                       env=dict(os.environ, MTQ_NO_CURRENT_LINK="1"))
    if check and p.returncode != 0:
        raise RuntimeError("mtq %s failed: %s%s" % (" ".join(args), p.stdout, p.stderr))
    return p


def status(run_dir):
    p = mtq("status", "--json", "--wait-ms", "2000", "--run-dir", run_dir, check=False)
    try:
        return {(r["role"], r["id"]): r for r in json.loads(p.stdout or "[]")}
    except json.JSONDecodeError:
        return {}


def config_value(config, field, default):
    """A number from the run config's text (the launcher validated it)."""
    with open(config) as f:
        m = re.search(r"\b%s:\s*([0-9]+)" % field, f.read())
    return int(m.group(1)) if m else default


def last_metric_step(run_dir):
    """The update_step of the learner's newest metrics row (0 without one)."""
    path = os.path.join(run_dir, "metrics", "learner-0.jsonl")
    step = 0
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                try:
                    step = json.loads(line).get("update_step", step)
                except json.JSONDecodeError:
                    pass  # a row cut by the kill
    return step


def transitions_lost(incarnations, accounting):
    """Lost seqs by coverage. incarnations: (actor, first_seq) -> seq_end the
    actor reported; accounting: the replay server's seq_accounting."""
    server = {(i["actor"], i["first_seq"]): i for i in accounting.get("incarnations", [])}
    gaps = sum(i["gaps"] for i in server.values())
    tails = 0
    for key, seq_end in incarnations.items():
        received_to = server[key]["next_seq"] if key in server else key[1]
        tails += max(0, seq_end - received_to)
    return gaps, tails


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=10)
    ap.add_argument("--kill-every", type=float, default=30)
    ap.add_argument("--settle", type=float, default=30,
                    help="seconds without kills before the clean end")
    ap.add_argument("--config", default=os.path.join(ROOT, "deploy", "configs", "soak.pbtxt"))
    ap.add_argument("--run-dir")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    rng = random.Random(args.seed)
    run_dir = os.path.abspath(args.run_dir or os.path.join(
        ROOT, "runs", "soak-" + time.strftime("%Y%m%d-%H%M%S")))
    os.makedirs(run_dir, exist_ok=True)
    log = open(os.path.join(run_dir, "soak.log"), "a")
    checkpoint_every = config_value(args.config, "checkpoint_every_updates", 10000)
    capacity = config_value(args.config, "capacity_per_task", 200000)

    def say(msg):
        line = "[%7.1fs] %s" % (time.time() - t0, msg)
        print(line, flush=True)
        log.write(line + "\n")
        log.flush()

    t0 = time.time()
    mtq("up", args.config, "--run-dir", run_dir, "--detach")
    say("cluster up in %s (%s)" % (run_dir, " ".join(sys.argv)))
    incarnations = {}        # (actor id, first_seq) -> newest seq_end seen
    learner_last_version = 0
    actor_version = {}
    version_regressions = []
    learner_kills = []       # [{"metrics_step": n, "resumed_from": m, "lost": k}]
    pending_learner = None
    kills = []
    victims = []             # the current round: every process once, shuffled
    accounting, replay = {}, {}
    max_table = 0
    next_kill = time.time() + args.kill_every * rng.uniform(0.5, 1.5)
    end = t0 + args.minutes * 60
    try:
        while time.time() < end:
            snap = status(run_dir)
            for (role, pid_id), r in snap.items():
                c = r.get("counters") or {}
                if not c:
                    continue
                if role == "actor" and c.get("first_seq"):
                    key = (pid_id, c["first_seq"])
                    incarnations[key] = max(incarnations.get(key, 0), c.get("seq_end", 0))
                    v = c.get("policy_version", 0)
                    if 0 < v < actor_version.get(pid_id, 0):
                        version_regressions.append(("actor:%d" % pid_id, actor_version[pid_id], v))
                    if v > 0:
                        actor_version[pid_id] = max(actor_version.get(pid_id, 0), v)
                if role == "replay":
                    replay = c
                    accounting = c.get("seq_accounting") or accounting
                    max_table = max([max_table] + (c.get("online_size_per_task") or []))
                if role == "learner":
                    if pending_learner is not None and c.get("resumed_from", 0) > 0:
                        k = pending_learner
                        k["resumed_from"] = c["resumed_from"]
                        k["lost"] = max(0, k["metrics_step"] - c["resumed_from"])
                        say("learner resumed from %d (its metrics had reached %d): %d updates "
                            "lost" % (c["resumed_from"], k["metrics_step"], k["lost"]))
                        pending_learner = None
                    if pending_learner is None:
                        v = c.get("policy_version", 0)
                        if v < learner_last_version:
                            version_regressions.append(("learner", learner_last_version, v))
                        learner_last_version = max(learner_last_version, v)
            if (time.time() >= next_kill and pending_learner is None and
                    time.time() < end - args.settle):
                with open(os.path.join(run_dir, "cluster.json")) as f:
                    procs = json.load(f)["processes"]
                if not victims:
                    victims = [(p["role"], p["id"]) for p in procs]
                    rng.shuffle(victims)
                role, pid_id = victims.pop()
                pid = next(p["pid"] for p in procs if (p["role"], p["id"]) == (role, pid_id))
                try:
                    os.kill(pid, signal.SIGKILL)
                except OSError:
                    pass
                while True:
                    try:
                        os.kill(pid, 0)
                        time.sleep(0.02)
                    except OSError:
                        break
                if role == "learner":
                    pending_learner = {"metrics_step": last_metric_step(run_dir)}
                    learner_kills.append(pending_learner)
                mtq("restart", "%s:%d" % (role, pid_id), "--run-dir", run_dir)
                kills.append({"t": round(time.time() - t0, 1), "target": "%s:%d" % (role, pid_id)})
                say("SIGKILL %s:%d (pid %d), restarted" % (role, pid_id, pid))
                next_kill = time.time() + args.kill_every * rng.uniform(0.5, 1.5)
            time.sleep(1)
        # Clean end: SIGTERM the actors; each logs its incarnation's seqs as it stops.
        with open(os.path.join(run_dir, "cluster.json")) as f:
            procs = json.load(f)["processes"]
        actors = [p for p in procs if p["role"] == "actor"]
        for p in actors:
            os.killpg(p["pid"], signal.SIGTERM)
        for p in actors:
            while True:
                try:
                    os.kill(p["pid"], 0)
                    time.sleep(0.05)
                except OSError:
                    break
        for p in actors:
            with open(os.path.join(run_dir, "logs", "actor-%d.log" % p["id"])) as f:
                stops = [m for m in map(STOP_LINE.search, f) if m]
            if stops:
                key = (p["id"], int(stops[-1].group(1)))
                incarnations[key] = max(incarnations.get(key, 0), int(stops[-1].group(2)))
        deadline = time.time() + 60  # the replay server takes what is still in flight
        while time.time() < deadline:
            replay = status(run_dir).get(("replay", 0), {}).get("counters") or replay
            accounting = replay.get("seq_accounting") or accounting
            gaps, tails = transitions_lost(incarnations, accounting)
            if tails == 0:
                break
            time.sleep(1)
        learner = status(run_dir).get(("learner", 0), {}).get("counters") or {}
    finally:
        mtq("down", "--run-dir", run_dir, check=False)
    gaps, tails = transitions_lost(incarnations, accounting)
    sent = sum(seq_end - first for (_, first), seq_end in incarnations.items())
    killed_roles = sorted({k["target"].split(":")[0] for k in kills})
    updates_lost_max = max([k.get("lost", 0) for k in learner_kills] or [0])
    checks = {
        "no transition lost": gaps + tails == 0,
        "learner loss within one checkpoint interval (%d)" % checkpoint_every:
            updates_lost_max <= checkpoint_every and all("lost" in k for k in learner_kills),
        "policy versions monotonic": not version_regressions,
        "every role killed": set(killed_roles) >= {"actor", "replay", "learner", "discriminator"},
        "a table filled (%d)" % capacity: max_table >= capacity,
    }
    result = {
        "minutes": args.minutes, "command": " ".join(sys.argv), "kills": kills,
        "killed_roles": killed_roles,
        "actor_incarnations": len(incarnations),
        "transitions_logged_or_sent": sent,
        "transitions_lost": gaps + tails, "lost_gaps": gaps, "lost_tails": tails,
        "seq_accounting": {k: accounting.get(k) for k in ("accepted", "rejected", "gaps",
                                                          "evicted")},
        "largest_table": max_table,
        "replay_duplicates_dropped": replay.get("store_dropped", {}).get("duplicates"),
        "learner_kills": learner_kills,
        "learner_updates_lost_max": updates_lost_max,
        "learner_final_update_step": learner.get("update_step"),
        "version_regressions": version_regressions,
        "checks": checks,
        "pass": all(checks.values()),
    }
    with open(os.path.join(run_dir, "soak.json"), "w") as f:
        json.dump(result, f, indent=1)
    say("result: " + json.dumps(result))
    failed = [name for name, ok in checks.items() if not ok]
    say("%s: %d of %d logged or sent transitions lost (%d gaps, %d tails), %d evicted; "
        "learner loss max %d updates; %d kills of %s%s" % (
            "PASS" if not failed else "FAIL", gaps + tails, sent, gaps, tails,
            accounting.get("evicted") or 0, updates_lost_max, len(kills),
            ",".join(killed_roles), "" if not failed else "; failed: " + "; ".join(failed)))
    return 0 if not failed else 1


if __name__ == "__main__":
    sys.exit(main())
