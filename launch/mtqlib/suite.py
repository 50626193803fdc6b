"""`mtq test`: the C++ suite (ctest) and the launcher's own unit tests (pytest)."""
import importlib.util
import os
import subprocess
import sys

from .errors import LaunchError
from .paths import ROOT

LAUNCHER_TESTS = os.path.join("tests", "launcher")
DEBIAN_PYTHON = "/usr/bin/python3"


def pytest_python():
    """An interpreter that has pytest: this one, else Debian's (pyenv's python3
    may lack python3-pytest, as report.py finds it may lack matplotlib)."""
    if importlib.util.find_spec("pytest") is not None:
        return sys.executable
    debian = DEBIAN_PYTHON
    if os.path.exists(debian) and subprocess.run([debian, "-c", "import pytest"],
                                                 capture_output=True).returncode == 0:
        return debian
    raise LaunchError("python3 -m pytest: no module named pytest (the launcher's unit tests "
                      "need it); install python3-pytest (launch/setup.sh installs it)")


def cmd_test(args):
    build = os.path.join(ROOT, "build")
    if not os.path.exists(os.path.join(build, "CMakeCache.txt")):
        raise LaunchError("no build/; run launch/setup.sh first")
    # Before ctest: a missing pytest should not be found out an hour later.
    python = pytest_python()
    cmd = ["ctest", "--test-dir", build, "--output-on-failure", "-j", str(args.jobs)]
    if args.filter:
        cmd += ["-R", args.filter]
    ctest_rc = subprocess.call(cmd)
    pytest_cmd = [python, "-m", "pytest", "-q", LAUNCHER_TESTS]
    print("mtq: launcher unit tests: %s" % " ".join(pytest_cmd), flush=True)
    pytest_rc = subprocess.call(pytest_cmd, cwd=ROOT)
    failed = [what for what, rc in (("ctest (exit %d)" % ctest_rc, ctest_rc),
                                    ("the launcher unit tests (pytest, exit %d)" % pytest_rc,
                                     pytest_rc)) if rc != 0]
    if failed:
        # ctest's status first: it was the one `mtq test` exited with.
        raise LaunchError("%s failed" % " and ".join(failed), ctest_rc or pytest_rc)
