"""Where things are: the repository, the binaries, the current run folder."""
import os

from .errors import LaunchError

# launch/mtqlib/paths.py -> the repository.
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BIN = os.environ.get("MTQ_BIN", os.path.join(ROOT, "build", "bin"))


def binary(name):
    path = os.path.join(BIN, name)
    if not os.path.exists(path):
        raise LaunchError("%s not found; build first (launch/setup.sh)" % path)
    return path


def private_dir(path, subs=()):
    """path (and path/sub for each of subs) made, path itself 0700 even when it
    was there before: a run folder holds weights, keys and the WAL, and other
    users of a shared host have no business in it (docs/security.md)."""
    os.makedirs(path, mode=0o700, exist_ok=True)
    os.chmod(path, 0o700)
    for sub in subs:
        os.makedirs(os.path.join(path, sub), exist_ok=True)
    return path


def current_run(args_run_dir):
    if args_run_dir:
        return os.path.abspath(args_run_dir)
    link = os.path.join(ROOT, "runs", "current")
    if os.path.exists(link):
        return os.path.realpath(link)
    raise LaunchError("no --run-dir given and no runs/current")
