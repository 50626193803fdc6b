"""The cluster's processes on this machine: start, stop, alive (a zombie is
dead), what /proc says of them, the launcher's own signals."""
import importlib.util
import os
import shutil
import signal
import subprocess
import sys
import time

from .errors import LaunchError
from .paths import ROOT, binary

# The binary of each role, for process entries that do not name one
# (`mtq-config cluster` names it: a single life's actor is mtq-life-actor).
ROLE_BINARY = {
    "actor": "mtq-actor",
    "replay": "mtq-replay",
    "learner": "mtq-learner",
    "discriminator": "mtq-discriminator",
    "heartbeat": "mtq-heartbeat",
}


def cmdline(pid):
    """The argv of pid as /proc has it (bytes), or None when it cannot be read."""
    try:
        with open("/proc/%d/cmdline" % pid, "rb") as f:
            return f.read().split(b"\0")
    except OSError:
        return None


def proc_state(pid):
    """The state letter of /proc/PID/stat ("R", "S", "Z", ...), or None when it
    cannot be read."""
    try:
        with open("/proc/%d/stat" % pid) as f:
            # The command name in parentheses may hold spaces and ")".
            return f.read().rpartition(")")[2].split()[0]
    except (OSError, IndexError):
        return None


def alive(pid):
    try:
        os.kill(pid, 0)
    except OSError:
        return False
    try:  # a zombie child of ours is dead
        done, _ = os.waitpid(pid, os.WNOHANG)
        return done == 0
    except ChildProcessError:
        pass
    # Someone else's zombie is dead too: a detached launcher's processes are
    # reparented, and not every init reaps them at once. Unreadable: alive.
    return proc_state(pid) != "Z"


# The DDS participant ids the launcher gives its processes, one fresh id at
# every start: the peers of a killed participant keep its shared-memory port
# mapped, and a successor on the same id (so the same port) would be deaf to
# them. Tools and hand-started processes take the lowest free ids, below these.
PARTICIPANT_IDS = range(20, 120)


def next_participant_id(state):
    """The next id of the launcher's rotation (kept in the state as
    "next_participant_id"), skipping ids the state's processes hold."""
    held = {p.get("participant_id") for p in state.get("processes", [])}
    first = state.get("next_participant_id", PARTICIPANT_IDS.start)
    n = len(PARTICIPANT_IDS)
    for step in range(n):
        pid = PARTICIPANT_IDS.start + (first - PARTICIPANT_IDS.start + step) % n
        if pid not in held:
            state["next_participant_id"] = PARTICIPANT_IDS.start + (
                pid - PARTICIPANT_IDS.start + 1) % n
            return pid
    raise LaunchError("no free DDS participant id left for this host (%d processes)" % n)


def discovery_command(proc):
    """A discovery server of the layout: Fast DDS's own (fastdds-tools), on the
    address dds.discovery.servers[id] gives it (`listen`, from mtq-config)."""
    fastdds = shutil.which("fastdds")
    if fastdds is None:
        raise LaunchError("discovery:%d needs `fastdds` (Debian's fastdds-tools)" % proc["id"])
    ip, _, port = proc["listen"].rpartition(":")
    profile = "mtq_discovery_server@" + os.path.join(ROOT, "deploy", "dds_profiles.xml")
    return [fastdds, "discovery", "-i", str(proc["id"]), "-l", ip, "-p", port, "-x", profile]


def start_process(run_dir, proc, log_level="info"):
    role, pid_id = proc["role"], proc["id"]
    if role == "discovery":
        cmd = discovery_command(proc)
    else:
        # An actor added with its own tasks reads its own copy of the config.
        config = proc.get("config") or os.path.join(run_dir, "config.pbtxt")
        cmd = [binary(proc.get("binary") or ROLE_BINARY[role]), "--config", config,
               "--run-dir", run_dir, "--id", str(pid_id),
               "--log-level", log_level]
    if proc.get("participant_id") is not None and role != "discovery":
        cmd += ["--participant-id", str(proc["participant_id"])]
    out = open(os.path.join(run_dir, "logs", "%s-%d.out" % (role, pid_id)), "ab")
    p = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, start_new_session=True,
                         env=dict(os.environ, MTQ_ROOT=ROOT))
    return p.pid


def stop_pids(pids, timeout=15.0):
    """SIGTERM to each process group, SIGKILL to what still runs after timeout."""
    for pid in pids:
        try:
            os.killpg(pid, signal.SIGTERM)
        except OSError:
            pass
    deadline = time.time() + timeout
    while time.time() < deadline and any(alive(p) for p in pids):
        time.sleep(0.1)
    for pid in pids:
        if alive(pid):
            try:
                os.killpg(pid, signal.SIGKILL)
            except OSError:
                pass


def shm_clean():
    if shutil.which("fastdds"):
        subprocess.run(["fastdds", "shm", "clean"], capture_output=True)


DEBIAN_PYTHON = "/usr/bin/python3"


def python_with(modules, packages, debian=DEBIAN_PYTHON):
    """An interpreter that imports every one of `modules`: this one, else
    Debian's (pyenv's python3 may lack Debian's python3-* packages); else a
    LaunchError naming the `packages` to install."""
    if all(importlib.util.find_spec(m) is not None for m in modules):
        return sys.executable
    probe = "; ".join("import " + m for m in modules)
    if os.path.exists(debian) and subprocess.run([debian, "-c", probe],
                                                 capture_output=True).returncode == 0:
        return debian
    raise LaunchError("python3 cannot import %s; install %s (launch/setup.sh installs it)"
                      % (", ".join(modules), packages))


def run_tool(name, *argv, capture=False):
    cmd = [binary(name)] + list(argv)
    if capture:
        return subprocess.run(cmd, capture_output=True, text=True)
    return subprocess.run(cmd)


def raise_on_sigterm():
    """SIGTERM (e.g. from a job runner) unwinds like Ctrl-C, so clusters are taken down."""
    def handler(sig, frame):
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, handler)
