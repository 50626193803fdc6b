"""Shared parts of the launcher's tests: launch/ on sys.path (for mtqlib),
real child processes that are always killed at the end, stand-ins for the
C++ binaries that the tests cannot build, and the launcher run as the C++
tests run it (a subprocess)."""
import json
import os
import signal
import subprocess
import sys
import time

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LAUNCH = os.path.join(REPO, "launch")
MTQ = os.path.join(LAUNCH, "mtq")
sys.path.insert(0, LAUNCH)

from mtqlib import paths  # noqa: E402
from mtqlib.processes import cmdline  # noqa: E402


def wait_until(cond, timeout=5.0, interval=0.01):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if cond():
            return True
        time.sleep(interval)
    return cond()


class Spawner:
    """Starts real processes in sessions of their own (as start_process does)
    and kills every group it started when the test ends, whatever happened."""

    def __init__(self):
        self.popens = []
        self.pids = []

    def __call__(self, argv, **kw):
        kw.setdefault("start_new_session", True)
        p = subprocess.Popen(argv, **kw)
        self.popens.append(p)
        self.pids.append(p.pid)
        return p

    def sleeper(self, *extra_argv):
        """A Python process that sleeps; extra_argv lands in its /proc cmdline."""
        p = self([sys.executable, "-c", "import time; time.sleep(60)", *extra_argv])
        # Popen returns once the exec began, and the new argv shows in /proc a
        # little later: wait for it, as a process the launcher started long ago has it.
        assert wait_until(lambda: (cmdline(p.pid) or [b""])[0] == sys.executable.encode())
        return p

    def adopt(self, pid):
        """A process someone else started (the launcher): killed at the end too."""
        self.pids.append(pid)

    def cleanup(self):
        for pid in self.pids:
            try:
                os.killpg(pid, signal.SIGKILL)
            except OSError:
                pass
        for p in self.popens:
            try:
                p.wait(timeout=5)
            except (subprocess.TimeoutExpired, ChildProcessError):
                pass


@pytest.fixture
def spawn():
    s = Spawner()
    yield s
    s.cleanup()


@pytest.fixture
def bin_dir(tmp_path, monkeypatch):
    """MTQ_BIN for this test: an empty folder that write() fills with shell
    scripts standing in for the C++ binaries (the real ones need the build)."""
    d = tmp_path / "bin"
    d.mkdir()

    def write(name, body):
        path = d / name
        path.write_text("#!/bin/sh\n" + body)
        path.chmod(0o755)
        return str(path)

    write.path = str(d)
    monkeypatch.setattr(paths, "BIN", str(d))
    return write


@pytest.fixture
def mtq(tmp_path, bin_dir):
    """Runs `launch/mtq ARGS` as the C++ tests do: MTQ_BIN set, runs/current
    left alone, and a PATH without fastdds so that no test cleans the
    machine's shared memory under a running cluster."""
    empty_path = tmp_path / "path"
    empty_path.mkdir()

    def run(*args, env=None):
        e = dict(os.environ, MTQ_BIN=bin_dir.path, MTQ_NO_CURRENT_LINK="1",
                 PATH=str(empty_path), **(env or {}))
        return subprocess.run([sys.executable, MTQ] + [str(a) for a in args],
                              capture_output=True, text=True, env=e, timeout=60)
    return run


def cluster_stub(bin_dir, cluster):
    """mtq-config that validates nothing and prints `cluster`."""
    bin_dir("mtq-config", "exec /bin/cat <<'EOF'\n%s\nEOF\n" % json.dumps(cluster))


def record(run_dir, processes, **extra):
    """cluster.json as `mtq up` writes it: the cluster's entries with their pids."""
    from mtqlib.cluster import save_state
    state = dict({"run_dir": str(run_dir), "config": "cfg", "host": None,
                  "cluster_size": len(processes), "processes": processes}, **extra)
    save_state(str(run_dir), state)
    return state
