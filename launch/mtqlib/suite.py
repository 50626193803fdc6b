"""`mtq test`: the C++ suite (ctest) and the launcher's own unit tests (pytest),
then two checks over what they ran: every skipped test must be in
tests/allowed_skips.txt with its reason (mtqlib/skips.py), so a skip is a
failure CI sees; and the tests that ran must be those tests/inventory.txt
lists (mtqlib/inventory.py), so a test that silently stops running is one too."""
import os
import subprocess
import sys

from . import inventory, skips
from .errors import LaunchError
from .paths import ROOT
from .processes import python_with

LAUNCHER_TESTS = os.path.join("tests", "launcher")
ALLOWED_SKIPS = os.path.join("tests", "allowed_skips.txt")
INVENTORY = inventory.INVENTORY
DEBIAN_PYTHON = "/usr/bin/python3"


def pytest_python():
    """An interpreter that has pytest (the launcher's unit tests need it)."""
    return python_with(["pytest"], "python3-pytest", debian=DEBIAN_PYTHON)


def cmd_test(args):
    build = os.path.join(ROOT, "build")
    if not os.path.exists(os.path.join(build, "CMakeCache.txt")):
        raise LaunchError("no build/; run launch/setup.sh first")
    # Before ctest: a missing pytest should not be found out an hour later.
    python = pytest_python()
    tests_dir = os.path.join(build, "tests")
    if not os.path.isdir(tests_dir) or not os.listdir(tests_dir):
        # setup.sh without --tests builds the programs only.
        print("mtq: the test binaries are not built; cmake --build %s" % build, flush=True)
        if subprocess.call(["cmake", "--build", build, "-j", str(os.cpu_count() or 2)]) != 0:
            raise LaunchError("the build failed; nothing was tested")
    ctest_junit = os.path.join(build, "ctest-junit.xml")
    pytest_junit = os.path.join(build, "pytest-junit.xml")
    for stale in (ctest_junit, pytest_junit):  # a file of an earlier run must not pass for this one
        if os.path.exists(stale):
            os.remove(stale)
    # --no-tests=error: a filter or a build that yields no test fails, not passes.
    cmd = ["ctest", "--test-dir", build, "--output-on-failure", "--no-tests=error", "-j",
           str(args.jobs), "--output-junit", ctest_junit]
    if args.filter:
        cmd += ["-R", args.filter]
    ctest_rc = subprocess.call(cmd)
    pytest_cmd = [python, "-m", "pytest", "-q", "-rs", "--junitxml=" + pytest_junit,
                  LAUNCHER_TESTS]
    print("mtq: launcher unit tests: %s" % " ".join(pytest_cmd), flush=True)
    pytest_rc = subprocess.call(pytest_cmd, cwd=ROOT)
    # Skips: after both ran, over what ran (with --filter, ctest's filtered tests).
    skip_msg = skips.report(*skips.check(ctest_junit, pytest_junit,
                                         os.path.join(ROOT, ALLOWED_SKIPS)), ALLOWED_SKIPS)
    if skip_msg:
        print("mtq: skip check: " + skip_msg, file=sys.stderr, flush=True)
    else:
        print("mtq: skip check: no skipped test outside " + ALLOWED_SKIPS, flush=True)
    inventory_msg = inventory_check(ctest_junit, pytest_junit, bool(args.filter))
    failed = [what for what, rc in (("ctest (exit %d)" % ctest_rc, ctest_rc),
                                    ("the launcher unit tests (pytest, exit %d)" % pytest_rc,
                                     pytest_rc),
                                    ("the skip check (above)", 1 if skip_msg else 0),
                                    ("the inventory check (above)", 1 if inventory_msg else 0))
              if rc != 0]
    if failed:
        # ctest's status first: it was the one `mtq test` exited with; then pytest's.
        raise LaunchError("%s failed" % " and ".join(failed), ctest_rc or pytest_rc or 1)


def inventory_check(ctest_junit, pytest_junit, ctest_subset):
    """Prints the inventory check's outcome; returns its message on a failure.
    With -R (`ctest_subset`) the ctest tests that did not run are not missed."""
    msg = inventory.report(*inventory.check(ctest_junit, pytest_junit,
                                            os.path.join(ROOT, INVENTORY), ctest_subset),
                           INVENTORY)
    if msg:
        print("mtq: inventory check: " + msg, file=sys.stderr, flush=True)
    else:
        print("mtq: inventory check: the tests that ran are those %s lists%s"
              % (INVENTORY, " (ctest: the -R subset)" if ctest_subset else ""), flush=True)
    return msg
