"""The other hosts of a cluster, over ssh (OpenSSH): `up --ssh` on the head
node starts each other host's share with that host's own launcher, and
`down` and `restart` on the head reach them the same way.

A host of the layout is an ssh destination ("box2", "user@box2", an
address). Every host has the repository at the same path as the head (or
$MTQ_REMOTE_ROOT), built; the run folder has the same path on every host.
$MTQ_SSH is the ssh command (default: ssh in batch mode, 10 s to connect), for
a key or options: MTQ_SSH="ssh -i ~/.ssh/mtq -o StrictHostKeyChecking=accept-new".
"""
import os
import shlex
import subprocess

from .errors import LaunchError
from .paths import ROOT

LOCAL_NAMES = {"localhost", "127.0.0.1"}
# Passed on to the remote launchers when set here (tests point every host at one build).
FORWARDED_ENV = ("MTQ_BIN", "MTQ_NO_CURRENT_LINK")


def ssh_command():
    return shlex.split(os.environ.get("MTQ_SSH", "ssh -o BatchMode=yes -o ConnectTimeout=10"))


def remote_root():
    return os.environ.get("MTQ_REMOTE_ROOT", ROOT)


def run_on(host, command, stdin=None, timeout=120):
    """Runs the shell `command` on `host`; returns (rc, output)."""
    try:
        p = subprocess.run(ssh_command() + [host, command], input=stdin, capture_output=True,
                           text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return 124, "ssh %s: no answer in %d s" % (host, timeout)
    return p.returncode, (p.stdout + p.stderr).strip()


def launcher(args):
    """The remote launcher's command line: `launch/mtq ARGS` in the remote checkout."""
    env = " ".join("%s=%s" % (k, shlex.quote(os.environ[k])) for k in FORWARDED_ENV
                   if k in os.environ)
    return "cd %s && %s %s/launch/mtq %s" % (
        shlex.quote(remote_root()), ("env " + env) if env else "", shlex.quote(remote_root()),
        " ".join(shlex.quote(a) for a in args))


def start_host(host, config, run_dir, log_level):
    """Copies the config into the host's run folder and starts its share there."""
    remote_config = os.path.join(run_dir, "cluster-config.pbtxt")
    with open(config) as f:
        text = f.read()
    rc, out = run_on(host, "mkdir -p %s && cat > %s" % (shlex.quote(run_dir),
                                                       shlex.quote(remote_config)), stdin=text)
    if rc != 0:
        raise LaunchError("cannot reach %s over ssh to copy the config: %s" % (host, out))
    rc, out = run_on(host, launcher(["up", remote_config, "--host", host, "--run-dir", run_dir,
                                     "--detach", "--log-level", log_level]), timeout=180)
    if rc != 0:
        raise LaunchError("%s: `mtq up` failed (rc %d): %s" % (host, rc, out))
    return out


def on_host(host, run_dir, args):
    """`launch/mtq ARGS --run-dir RUN_DIR` on `host`; raises on failure."""
    rc, out = run_on(host, launcher(list(args) + ["--run-dir", run_dir]))
    if rc != 0:
        raise LaunchError("%s: `mtq %s` failed (rc %d): %s" % (host, " ".join(args), rc, out))
    return out
