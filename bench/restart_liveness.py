#!/usr/bin/env python3
"""Restart liveness (not in CI): does the cluster still move after a kill -9?

  bench/restart_liveness.py RUN_DIR [RESTARTS] [ROLE]   (default 6, replay)

Starts deploy/configs/soak.pbtxt with `launch/mtq up --detach`, then RESTARTS
times: SIGKILL the ROLE:0 process, `launch/mtq restart ROLE:0`, wait 3 s, and
check over the next 6 s that the replay server takes batches (batches_in
rises) and the learner updates (update_step rises). Prints one line per
restart and the count that stalled: 7 of 8 replay restarts stalled before
the launcher gave each start a fresh DDS participant id, 0 of 6 after (docs/performance.md).
"""
import json
import os
import signal
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MTQ = [sys.executable, os.path.join(ROOT, "launch", "mtq")]
ENV = dict(os.environ, MTQ_NO_CURRENT_LINK="1")


def mtq(*args):
    return subprocess.run(MTQ + list(args), capture_output=True, text=True, env=ENV)


def counters(run_dir):
    p = mtq("status", "--json", "--wait-ms", "1500", "--run-dir", run_dir)
    try:
        return {(r["role"], r["id"]): r.get("counters") or {} for r in json.loads(p.stdout or "[]")}
    except json.JSONDecodeError:
        return {}


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    run_dir = os.path.abspath(sys.argv[1])
    restarts = int(sys.argv[2]) if len(sys.argv) > 2 else 6
    role = sys.argv[3] if len(sys.argv) > 3 else "replay"
    if os.path.exists(run_dir):
        sys.exit("%s exists; give a new run folder" % run_dir)
    print("command: %s" % " ".join(sys.argv), flush=True)
    mtq("up", os.path.join(ROOT, "deploy", "configs", "soak.pbtxt"), "--run-dir", run_dir,
        "--detach")
    stalled = 0
    try:
        time.sleep(12)
        for i in range(restarts):
            with open(os.path.join(run_dir, "cluster.json")) as f:
                procs = json.load(f)["processes"]
            victim = next(p for p in procs if (p["role"], p["id"]) == (role, 0))
            os.kill(victim["pid"], signal.SIGKILL)
            time.sleep(0.3)
            mtq("restart", "%s:0" % role, "--run-dir", run_dir)
            time.sleep(3)
            before = counters(run_dir)
            time.sleep(6)
            after = counters(run_dir)
            b = [c.get(("replay", 0), {}).get("batches_in", 0) for c in (before, after)]
            u = [c.get(("learner", 0), {}).get("update_step", 0) for c in (before, after)]
            ok = b[1] > b[0] and u[1] > u[0]
            stalled += not ok
            print("restart %d of %s:0: replay batches_in %d -> %d, learner update %d -> %d%s" % (
                i + 1, role, b[0], b[1], u[0], u[1], "" if ok else "  STALLED"), flush=True)
    finally:
        mtq("down", "--run-dir", run_dir)
    print("stalled after %d of %d restarts" % (stalled, restarts))
    return 1 if stalled else 0


if __name__ == "__main__":
    sys.exit(main())
