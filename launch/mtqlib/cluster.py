"""A cluster on this machine: its config (validated by mtq-config), its state
file (RUN/cluster.json: what was started, with pids), and the commands that
start, watch, stop and restart it."""
import json
import os
import shutil
import signal
import subprocess
import sys
import time

from .errors import LaunchError
from .paths import ROOT, binary, current_run, private_dir
from .processes import (alive, cmdline, next_participant_id, run_tool, shm_clean,
                        start_process, stop_pids)
from . import remote
from .layout import read_cluster
from .security import check_identities, run_security_text, warn_insecure

# Start order: servers first so clients find them.
ROLE_ORDER = ["discovery", "replay", "learner", "discriminator", "actor", "heartbeat"]
# Roles that publish no mtq/status (Fast DDS's discovery server): ready and
# listed when their process is alive.
SILENT_ROLES = {"discovery"}


def load_state(run_dir):
    path = os.path.join(run_dir, "cluster.json")
    if not os.path.exists(path):
        raise LaunchError("%s has no cluster.json; was it started with `mtq up`?" % run_dir)
    with open(path) as f:
        return json.load(f)


def save_state(run_dir, state):
    # Written aside and renamed: a reader never sees half a file.
    tmp = os.path.join(run_dir, "cluster.json.tmp")
    with open(tmp, "w") as f:
        json.dump(state, f, indent=1)
    os.replace(tmp, os.path.join(run_dir, "cluster.json"))


def live_processes(run_dir):
    """What run_dir's cluster.json lists as started and not stopped that still
    runs on this machine (its command line names run_dir: a reused pid does not)."""
    try:
        with open(os.path.join(run_dir, "cluster.json")) as f:
            state = json.load(f)
    except (OSError, ValueError):
        return []
    running = []
    for p in state.get("processes", []):
        if p.get("stopped") or not alive(p["pid"]):
            continue
        argv = cmdline(p["pid"])
        if argv is not None and run_dir.encode() in argv:
            running.append(p)
    return running


def refuse_if_running(run_dir):
    """A launcher killed without `down` leaves its processes running: a second
    replay server on the same WAL, a second learner on the same checkpoints."""
    running = live_processes(run_dir)
    if running:
        raise LaunchError(
            "%s: %s from an earlier start still running; `launch/mtq down --run-dir %s` first"
            % (run_dir, ", ".join("%s:%d (pid %d)" % (p["role"], p["id"], p["pid"])
                                  for p in running), run_dir), 2)


def status_snapshot(run_dir, wait_ms=1500, expect=0, state=""):
    cmd = [binary("mtq-status"), "--config", os.path.join(run_dir, "config.pbtxt"),
           "--run-dir", os.path.join(run_dir, "tmp"), "--json", "--wait-ms", str(wait_ms),
           "--log-level", "error"]
    if expect:
        cmd += ["--expect", str(expect)]
    if state:
        cmd += ["--state", state]
    p = subprocess.run(cmd, capture_output=True, text=True)
    try:
        return json.loads(p.stdout or "[]")
    except json.JSONDecodeError:
        return []


def processes_of_host(cluster, host, config):
    """The cluster's processes for `host` (every process when host is None)."""
    if host is None:
        return cluster["process"]
    mine = [p for p in cluster["process"] if p.get("host", "localhost") == host]
    if not mine:
        hosts = sorted({p.get("host", "localhost") for p in cluster["process"]})
        raise LaunchError("%s: no process has host \"%s\" (hosts: %s); nothing was started"
                          % (config, host, ", ".join(hosts)), 2)
    return mine


def cmd_hosts(args):
    config = os.path.abspath(args.config)
    cluster = read_cluster(config)
    by_host = {}
    for p in cluster["process"]:
        by_host.setdefault(p.get("host", "localhost"), []).append("%s:%d" % (p["role"], p["id"]))
    for host, procs in sorted(by_host.items()):
        print("%-20s %s" % (host, " ".join(procs)))
        print("%-20s   launch/mtq up %s --host %s --run-dir RUN" % ("", args.config, host))


def warn_if_open(cluster):
    """The named opt-out from a cluster no other host can reach says so at every start."""
    if cluster.get("insecure_network") and not cluster.get("secured"):
        sys.stderr.write(
            "mtq: WARNING: dds.insecure_network: true: discovery %s without dds.security. "
            "Anyone who can reach these hosts' networks can read every mtq/ topic (the policy's "
            "weights too) and write transitions and control commands (stop, export_prior) to the "
            "run. Turn on dds.security (docs/security.md) for networks you do not trust.\n"
            % cluster.get("discovery", "?"))
        sys.stderr.flush()


def up(config, run_dir=None, host=None, ssh=False, detach=False, ready_timeout=60,
       log_level="info", wait=True, insecure=False):
    """Starts the cluster of config in run_dir (a new runs/DATE without):
    only host's processes (with ssh, the others through their hosts'
    launchers), waits until it is ready and, unless detached or not `wait`,
    supervises it. A config that leaves dds.security off runs with the run's
    own CA (security.run_security_text) unless `insecure`. Returns
    (run_dir, state)."""
    config = os.path.abspath(config)
    cluster = read_cluster(config)
    if not cluster["process"]:
        raise LaunchError("%s: cluster has no process entries" % config, 2)
    # On several machines each launcher starts its host's share; DDS
    # discovery joins them into one cluster on dds.domain_id.
    if ssh:  # this machine's share here, every other host's through its own launcher
        here = host or "localhost"
        local = [p for p in cluster["process"] if p.get("host", "localhost") == here]
        others = sorted({p.get("host", "localhost") for p in cluster["process"]} - {here})
    else:
        local, others = processes_of_host(cluster, host, config), []
    check_identities(config, local)
    warn_if_open(cluster)
    run_dir = os.path.abspath(run_dir or os.path.join(
        ROOT, "runs", time.strftime("%Y%m%d-%H%M%S")))
    refuse_if_running(run_dir)
    private_dir(run_dir, ("logs", "metrics", "checkpoints", "data", "tmp"))
    secured = None if insecure or ssh else run_security_text(config, run_dir, cluster)
    if secured is None:
        shutil.copyfile(config, os.path.join(run_dir, "config.pbtxt"))
        if insecure and not cluster.get("secured"):
            warn_insecure()
    else:
        with open(os.path.join(run_dir, "config.pbtxt"), "w") as f:
            f.write(secured)
    # Tests and tools that always pass --run-dir set MTQ_NO_CURRENT_LINK=1 so
    # that they leave runs/current (someone else's run) alone.
    if not os.environ.get("MTQ_NO_CURRENT_LINK"):
        os.makedirs(os.path.join(ROOT, "runs"), exist_ok=True)
        link = os.path.join(ROOT, "runs", "current")
        if os.path.islink(link) or os.path.exists(link):
            os.remove(link)
        os.symlink(run_dir, link)
    procs = sorted(local, key=lambda p: (ROLE_ORDER.index(p["role"]), p["id"]))
    state = {"run_dir": run_dir, "config": config, "host": host,
             "cluster_size": sum(p["role"] not in SILENT_ROLES for p in cluster["process"]),
             "processes": [], "remote": []}
    for p in procs:
        entry = dict(p, participant_id=next_participant_id(state))
        entry["pid"] = start_process(run_dir, entry, log_level)
        state["processes"].append(entry)
        save_state(run_dir, state)
    print("mtq: started %d processes in %s" % (len(procs), run_dir))
    # Ready = every process started here reports on mtq/status (other hosts'
    # processes report on the same topic and are not counted).
    mine = {(p["role"], p["id"]) for p in procs if p["role"] not in SILENT_ROLES}
    deadline = time.time() + ready_timeout
    ready = []
    while time.time() < deadline:
        dead = [p for p in state["processes"] if not alive(p["pid"])]
        if dead:
            stop_pids([p["pid"] for p in state["processes"]])
            raise LaunchError("%s:%d died during start-up; see %s/logs/%s-%d.out" % (
                dead[0]["role"], dead[0]["id"], run_dir, dead[0]["role"], dead[0]["id"]))
        expect = sum(p["role"] not in SILENT_ROLES for p in cluster["process"])
        snap = status_snapshot(run_dir, wait_ms=1000, expect=expect)
        ready = [s for s in snap if (s["role"], s["id"]) in mine
                 and s["state"] in ("ready", "running", "waiting", "done")]
        if len(ready) >= len(mine):
            break
    if len(ready) < len(mine):
        stop_pids([p["pid"] for p in state["processes"]])
        seen = {(s["role"], s["id"]) for s in ready}
        missing = ["%s:%d" % key for key in sorted(mine - seen)]
        raise LaunchError("not ready after %.0f s: %s" % (ready_timeout, ", ".join(missing)))
    print("mtq: all %d processes ready" % len(procs))
    for other in others:
        state["remote"].append({"host": other, "run_dir": run_dir})
        save_state(run_dir, state)  # before the start: `down` reaches a half-started host
        try:
            remote.start_host(other, config, run_dir, log_level)
        except LaunchError:
            down_everywhere(run_dir, state)
            raise
        print("mtq: %s: its processes are ready (over ssh)" % other)
    if detach or not wait:
        return run_dir, state
    try:
        supervise(run_dir, state)
    finally:
        down_remote(state)
    return run_dir, state


def down_remote(state):
    """`mtq down` on every host the head started over ssh; the failures, as text."""
    failed = []
    for r in state.get("remote", []):
        try:
            remote.on_host(r["host"], r["run_dir"], ["down"])
        except LaunchError as e:
            failed.append(e.msg)
    return failed


def down_everywhere(run_dir, state):
    stop_pids([p["pid"] for p in state["processes"]])
    shm_clean()
    return down_remote(state)


def cmd_up(args):
    up(args.config, args.run_dir, host=args.host, ssh=args.ssh, detach=args.detach,
       ready_timeout=args.ready_timeout, log_level=args.log_level, insecure=args.insecure)


def supervise(run_dir, state, until=None):
    """Foreground: Ctrl-C stops everything; a process dying unexpectedly stops the cluster."""
    stopping = {"flag": False}

    def on_signal(sig, frame):
        stopping["flag"] = True
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    try:
        while not stopping["flag"]:
            if until is not None and until():
                break
            state = load_state(run_dir)  # restart may have changed pids
            for p in state["processes"]:
                if not alive(p["pid"]) and not p.get("stopped"):
                    stop_pids([q["pid"] for q in state["processes"]])
                    raise LaunchError("%s:%d (pid %d) died unexpectedly; see %s/logs/%s-%d.log" % (
                        p["role"], p["id"], p["pid"], run_dir, p["role"], p["id"]))
            time.sleep(0.5)
    finally:
        state = load_state(run_dir)
        stop_pids([p["pid"] for p in state["processes"]])
        shm_clean()
    print("mtq: stopped")


def cmd_down(args):
    down(current_run(args.run_dir))


def down(run_dir):
    """Stops run_dir's processes, on this host and the others (SIGTERM, then SIGKILL)."""
    state = load_state(run_dir)
    pids = [p["pid"] for p in state["processes"]]
    for p in state["processes"]:
        p["stopped"] = True
    save_state(run_dir, state)
    failed = down_everywhere(run_dir, state)
    left = [p for p in pids if alive(p)]
    if left or failed:
        raise LaunchError("; ".join((["still running: %s" % left] if left else []) + failed))
    hosts = len(state.get("remote", []))
    print("mtq: stopped %d processes of %s%s" % (
        len(pids), run_dir, " and those of %d other hosts" % hosts if hosts else ""))


def cmd_status(args):
    run_dir = current_run(args.run_dir)
    state = load_state(run_dir)
    # Wait for the whole cluster's reports: with --host, other hosts' processes
    # report too, and counting them would end the wait before ours are in.
    expect = max(sum(p["role"] not in SILENT_ROLES for p in state["processes"]),
                 state.get("cluster_size", 0))
    snap = {(s["role"], s["id"]): s for s in status_snapshot(run_dir, wait_ms=args.wait_ms,
                                                              expect=expect)}
    rows = []
    for p in state["processes"]:
        s = snap.get((p["role"], p["id"]), {})
        live = alive(p["pid"])
        silent = p["role"] in SILENT_ROLES and live
        rows.append({"role": p["role"], "id": p["id"], "host": s.get("host", p.get("host")),
                     "pid": p["pid"], "alive": live,
                     "state": "running" if silent else s.get("state", "unknown"),
                     "counters": s.get("counters", {})})
    # Other hosts' processes, as they report on mtq/status (alive: they do).
    local = {(p["role"], p["id"]) for p in state["processes"]}
    for key in sorted(set(snap) - local):
        s = snap[key]
        rows.append({"role": s["role"], "id": s["id"], "host": s.get("host"), "pid": s.get("pid"),
                     "alive": True, "state": s.get("state", "unknown"),
                     "counters": s.get("counters", {})})
    if args.json:
        print(json.dumps(rows))
    else:
        print("%-16s %-12s %-8s %-8s %-9s %s" % ("ROLE:ID", "HOST", "PID", "ALIVE", "STATE",
                                                  "COUNTERS"))
        for r in rows:
            print("%-16s %-12s %-8s %-8s %-9s %s" % (
                "%s:%d" % (r["role"], r["id"]), r["host"] or "-", r["pid"], r["alive"],
                r["state"], json.dumps(r["counters"])))


def cmd_topic(args):
    """mtq-topic on a run (the current one unless --run-dir): its config, its
    domain, logs under the run's tmp/; no --config needed."""
    if getattr(args, "config", None):
        config = os.path.abspath(args.config)
        log_dir = os.path.join("/tmp", "mtq-topic-%d" % os.getpid())
    else:
        run_dir = current_run(args.run_dir)
        config = os.path.join(run_dir, "config.pbtxt")
        log_dir = os.path.join(run_dir, "tmp")
        if not os.path.exists(config):
            raise LaunchError("%s has no config.pbtxt; was it started with `mtq up`?" % run_dir)
    argv = ["--config", config, "--run-dir", log_dir, "--log-level", "warn",
            "--seconds", str(args.seconds), "--window", str(args.window)]
    if getattr(args, "json", False):
        argv.append("--json")
    if getattr(args, "field", None):
        argv += ["--field", args.field]
    argv.append(args.verb)
    if args.topic:
        argv.append(args.topic)
    return run_tool("mtq-topic", *argv).returncode


def cmd_restart(args):
    run_dir = current_run(args.run_dir)
    state = load_state(run_dir)
    role, _, pid_id = args.target.partition(":")
    targets = [p for p in state["processes"]
               if p["role"] == role and (pid_id == "" or p["id"] == int(pid_id))]
    if not targets and state.get("remote"):
        # Another host's process: its own launcher restarts it.
        cluster = read_cluster(state["config"])
        hosts = {p.get("host") for p in cluster["process"]
                 if p["role"] == role and (pid_id == "" or p["id"] == int(pid_id))}
        for r in state["remote"]:
            if r["host"] in hosts:
                print(remote.on_host(r["host"], r["run_dir"], ["restart", args.target]))
                return
    if not targets:
        raise LaunchError("no process %s in %s" % (args.target, run_dir))
    for p in targets:
        p["stopped"] = True  # the supervisor must not treat this as a crash
    save_state(run_dir, state)
    stop_pids([p["pid"] for p in targets])
    # A killed process leaves its shared-memory port behind; a new process
    # that reuses it can stay deaf to the cluster. Clean the zombies (what no
    # live process holds) first, and start it on a fresh participant id (a
    # fresh port), since the peers still map the old one.
    shm_clean()
    for p in targets:
        p["participant_id"] = next_participant_id(state)
        p["pid"] = start_process(run_dir, p, args.log_level)
        p["stopped"] = False
        print("mtq: restarted %s:%d as pid %d" % (p["role"], p["id"], p["pid"]))
    save_state(run_dir, state)
