#!/usr/bin/env python3
"""Soak benchmark (not in CI): the full pipeline under random SIGKILLs.

  bench/soak.py [--minutes 10] [--kill-every 30] [--config deploy/configs/soak.pbtxt] [--run-dir D]

Starts the cluster with `launch/mtq up --detach`, kills a random process with
SIGKILL every ~kill-every seconds (jittered) and restarts it with
`launch/mtq restart ROLE:ID`, polls `launch/mtq status --json` once a second,
and at the end stops the actors cleanly (SIGTERM), then reports:
  - transitions lost: sent by the actors (per incarnation: the last
    transitions_sent seen, the final one from a clean stop) vs stored unique
    by the replay server (recovered from the WAL + inserted since its start);
  - learner updates lost per learner kill: last update_step seen before the
    kill minus the resumed_from of the restarted learner (goal: <= one
    checkpoint interval);
  - whether the learner's policy version, and each actor's, stayed monotonic.
Writes soak.json and soak.log into the run folder.
"""
import argparse
import json
import os
import random
import signal
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MTQ = os.path.join(ROOT, "launch", "mtq")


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


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=10)
    ap.add_argument("--kill-every", type=float, default=30)
    ap.add_argument("--config", default=os.path.join(ROOT, "deploy", "configs", "soak.pbtxt"))
    ap.add_argument("--run-dir")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    rng = random.Random(args.seed)
    run_dir = os.path.abspath(args.run_dir or os.path.join(ROOT, "runs", "soak-" + time.strftime("%Y%m%d-%H%M%S")))
    os.makedirs(run_dir, exist_ok=True)
    log = open(os.path.join(run_dir, "soak.log"), "a")

    def say(msg):
        line = "[%7.1fs] %s" % (time.time() - t0, msg)
        print(line, flush=True)
        log.write(line + "\n")
        log.flush()

    t0 = time.time()
    mtq("up", args.config, "--run-dir", run_dir, "--detach")
    say("cluster up in %s" % run_dir)
    # Per (role, id) incarnation: last counters seen.
    sent_done = 0            # transitions of finished actor incarnations
    last_sent = {}           # actor id -> transitions_sent of the live incarnation
    learner_last = {"update_step": 0, "policy_version": 0}
    actor_version = {}
    version_regressions = []
    learner_kills = []       # [{"last_seen": n, "resumed_from": m}]
    kills = []
    next_kill = time.time() + args.kill_every * rng.uniform(0.5, 1.5)
    pending_learner = None
    end = t0 + args.minutes * 60
    try:
        while time.time() < end:
            snap = status(run_dir)
            for (role, pid_id), r in snap.items():
                c = r.get("counters") or {}
                if not c:
                    continue
                if role == "actor":
                    last_sent[pid_id] = max(last_sent.get(pid_id, 0), c.get("transitions_sent", 0))
                    v = c.get("policy_version", 0)
                    if v < actor_version.get(pid_id, 0) and v > 0:
                        version_regressions.append(("actor:%d" % pid_id, actor_version[pid_id], v))
                    if v > 0:
                        actor_version[pid_id] = max(actor_version.get(pid_id, 0), v)
                if role == "learner":
                    if pending_learner is not None and c.get("resumed_from", 0) > 0:
                        pending_learner["resumed_from"] = c["resumed_from"]
                        pending_learner["lost"] = pending_learner["last_seen"] - c["resumed_from"]
                        say("learner resumed from %d (last seen %d): %d updates lost" % (
                            c["resumed_from"], pending_learner["last_seen"], pending_learner["lost"]))
                        pending_learner = None
                    if pending_learner is None:
                        v = c.get("policy_version", 0)
                        if v < learner_last["policy_version"]:
                            version_regressions.append(("learner", learner_last["policy_version"], v))
                        learner_last["policy_version"] = max(learner_last["policy_version"], v)
                        learner_last["update_step"] = max(learner_last["update_step"], c.get("update_step", 0))
            if time.time() >= next_kill and pending_learner is None:
                with open(os.path.join(run_dir, "cluster.json")) as f:
                    procs = json.load(f)["processes"]
                victim = rng.choice(procs)
                role, pid_id, pid = victim["role"], victim["id"], victim["pid"]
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
                if role == "actor":
                    sent_done += last_sent.pop(pid_id, 0)
                if role == "learner":
                    pending_learner = {"last_seen": learner_last["update_step"]}
                    learner_kills.append(pending_learner)
                mtq("restart", "%s:%d" % (role, pid_id), "--run-dir", run_dir)
                kills.append({"t": round(time.time() - t0, 1), "target": "%s:%d" % (role, pid_id)})
                say("SIGKILL %s:%d (pid %d), restarted" % (role, pid_id, pid))
                next_kill = time.time() + args.kill_every * rng.uniform(0.5, 1.5)
            time.sleep(1)
        # Clean end: SIGTERM the actors (their last batch is written and acknowledged).
        with open(os.path.join(run_dir, "cluster.json")) as f:
            procs = json.load(f)["processes"]
        actors = [p for p in procs if p["role"] == "actor"]
        snap = status(run_dir)
        for p in actors:
            c = snap.get(("actor", p["id"]), {}).get("counters") or {}
            last_sent[p["id"]] = max(last_sent.get(p["id"], 0), c.get("transitions_sent", 0))
            os.killpg(p["pid"], signal.SIGTERM)
        for p in actors:
            while True:
                try:
                    os.kill(p["pid"], 0)
                    time.sleep(0.05)
                except OSError:
                    break
        # The actors log their final step count; eval episodes are off, so steps == transitions.
        for p in actors:
            path = os.path.join(run_dir, "logs", "actor-%d.log" % p["id"])
            with open(path) as f:
                lines = [l for l in f if "stopping after" in l]
            if lines:
                last_sent[p["id"]] = max(last_sent.get(p["id"], 0), int(lines[-1].split("stopping after ")[1].split()[0]))
        sent = sent_done + sum(last_sent.values())
        stored = None
        for _ in range(60):  # the replay server drains what is in flight
            r = status(run_dir).get(("replay", 0), {}).get("counters") or {}
            if r:
                stored = r.get("inserts", 0) + r.get("recovered", 0)
                if stored >= sent:
                    break
            time.sleep(1)
        learner = status(run_dir).get(("learner", 0), {}).get("counters") or {}
    finally:
        mtq("down", "--run-dir", run_dir, check=False)
    result = {
        "minutes": args.minutes, "kills": kills,
        "transitions_sent": sent, "transitions_stored_unique": stored,
        "transitions_lost": None if stored is None else sent - stored,
        "replay_duplicates_dropped": r.get("store_dropped", {}).get("duplicates"),
        "learner_kills": learner_kills,
        "learner_updates_lost_max": max([k.get("lost", 0) for k in learner_kills] or [0]),
        "learner_final_update_step": learner.get("update_step"),
        "policy_version_monotonic": not version_regressions,
        "version_regressions": version_regressions,
    }
    with open(os.path.join(run_dir, "soak.json"), "w") as f:
        json.dump(result, f, indent=1)
    say("result: " + json.dumps(result))


if __name__ == "__main__":
    main()
