"""The cluster layout a run config names, as mtq-config validates and prints
it: read by `up`, the security files and the actor scaling alike."""
import json
import subprocess
import sys

from .errors import LaunchError
from .paths import binary


def read_cluster(config):
    """Validates the config with mtq-config (file:line:field on error) and returns the cluster."""
    p = subprocess.run([binary("mtq-config"), "--config", config, "cluster"],
                       capture_output=True, text=True)
    if p.returncode != 0:
        sys.stderr.write(p.stderr)
        raise LaunchError("invalid config; nothing was started", 2)
    return json.loads(p.stdout)
