"""The inventory of expected tests: tests/inventory.txt names every test that
`mtq test` runs, one a line, `ctest NAME` (as `ctest -N` lists it) or
`pytest NODEID` (as `pytest --collect-only -q tests/launcher` does), sorted.

After ctest and pytest, `mtq test` compares it with the tests their JUnit
files name. A listed test that did not run fails the run: a test binary that
was not built, a GoogleTest case that discovery lost or a launcher module
that stopped being collected would otherwise pass unseen. A test that ran
unlisted fails it too, so that the file follows the suite. With
`mtq test -R`, ctest runs a subset: then only that each ctest test which ran
is listed is checked (pytest always runs whole).

After adding, removing or renaming tests (and a full build, so that ctest -N
lists every binary's tests), regenerate and commit the file:
  python3 launch/mtqlib/inventory.py --write

Self-contained (no launcher imports), as skips.py, so that CI can also run
the check on its own:
  python3 launch/mtqlib/inventory.py CTEST.xml PYTEST.xml [--inventory FILE] [--ctest-subset]
"""
import importlib.util
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
INVENTORY = os.path.join("tests", "inventory.txt")
LAUNCHER_TESTS = os.path.join("tests", "launcher")
RUNNERS = ("ctest", "pytest")
REGENERATE = "python3 launch/mtqlib/inventory.py --write"
HEADER = """\
# The tests `launch/mtq test` must run, one a line, sorted: `ctest NAME` (as
# `ctest -N` lists it) or `pytest NODEID` (as `pytest --collect-only -q
# tests/launcher` does). After a full build, `%s`
# rewrites it; the check in launch/mtqlib/inventory.py fails a run that
# misses a listed test or runs one this file does not list.
""" % REGENERATE
# Long lists are cut: the first names say what happened, the count how much.
_MAX_LISTED = 40


class InventoryError(Exception):
    """The inventory, a JUnit file or a test listing could not be read."""


def read_inventory(path):
    """The set of (runner, name) the inventory lists."""
    if not os.path.exists(path):
        raise InventoryError("inventory %s is missing; write it with `%s`" % (path, REGENERATE))
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise InventoryError("inventory %s is unreadable: %s" % (path, e))
    listed = set()
    for n, line in enumerate(lines, 1):
        if not line.strip() or line.startswith("#"):
            continue
        runner, _, name = line.partition(" ")
        if runner not in RUNNERS or not name.strip():
            raise InventoryError("%s:%d: want `ctest NAME` or `pytest NODEID`, got %r"
                                 % (path, n, line))
        listed.add((runner, name.strip()))
    return listed


def _testcases(path, what):
    if not os.path.exists(path):
        raise InventoryError("%s JUnit file %s is missing" % (what, path))
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as e:
        raise InventoryError("%s JUnit file %s is unreadable: %s" % (what, path, e))
    if root.tag not in ("testsuite", "testsuites"):
        raise InventoryError("%s JUnit file %s: root element <%s>, not <testsuite>"
                             % (what, path, root.tag))
    return list(root.iter("testcase"))


def ctest_ran(path):
    """The names in ctest's --output-junit file (skipped tests included: the
    skip check judges those)."""
    return {tc.get("name", "") for tc in _testcases(path, "ctest")}


def pytest_ran(path):
    """The tests in pytest's --junitxml file, as classname::name."""
    ran = set()
    for tc in _testcases(path, "pytest"):
        cls, name = tc.get("classname", ""), tc.get("name", "")
        ran.add("%s::%s" % (cls, name) if cls else name)
    return ran


def junit_id(nodeid):
    """classname::name of a node ID, as pytest's JUnit writer names it
    (junitxml.mangle_test_address): the file's dotted path without .py, then
    the classes; a parameter's brackets may hold "::" and "/"."""
    path, bracket, params = nodeid.partition("[")
    names = path.split("::")
    names[0] = re.sub(r"\.py$", "", names[0].replace("/", "."))
    names[-1] += bracket + params
    return "::".join([".".join(names[:-1]), names[-1]]) if len(names) > 1 else names[0]


def check(ctest_junit, pytest_junit, inventory, ctest_subset=False):
    """(missing, unlisted, problems): the listed tests that did not run, the
    tests that ran unlisted (each as an inventory line), and the files that
    could not be read (each a failure too: nothing of theirs was checked)."""
    problems = []
    try:
        listed = read_inventory(inventory)
    except InventoryError as e:
        return [], [], [str(e)]
    missing, unlisted = [], []
    want_ctest = {n for r, n in listed if r == "ctest"}
    try:
        ran = ctest_ran(ctest_junit)
        if not ctest_subset:
            missing += ["ctest " + n for n in want_ctest - ran]
        unlisted += ["ctest " + n for n in ran - want_ctest]
    except InventoryError as e:
        problems.append(str(e))
    want_pytest = {junit_id(n): n for r, n in listed if r == "pytest"}
    try:
        ran = pytest_ran(pytest_junit)
        missing += ["pytest " + want_pytest[j] for j in set(want_pytest) - ran]
        unlisted += ["pytest %s (JUnit's classname::name)" % j for j in ran - set(want_pytest)]
    except InventoryError as e:
        problems.append(str(e))
    return sorted(missing), sorted(unlisted), problems


def _listed(lines):
    shown = ["  " + line for line in lines[:_MAX_LISTED]]
    if len(lines) > _MAX_LISTED:
        shown.append("  ... and %d more" % (len(lines) - _MAX_LISTED))
    return shown


def report(missing, unlisted, problems, inventory):
    """The message for a failed check; None where it passed."""
    if not missing and not unlisted and not problems:
        return None
    lines = []
    if missing:
        lines.append("%d test(s) in %s did not run:" % (len(missing), inventory))
        lines += _listed(missing)
    if unlisted:
        lines.append("%d test(s) ran that %s does not list:" % (len(unlisted), inventory))
        lines += _listed(unlisted)
    lines += problems
    if missing or unlisted:
        lines.append("A test added, removed or renamed on purpose: after a full build, `%s` "
                     "and commit %s. Otherwise a test binary was not built or a test module "
                     "not collected." % (REGENERATE, inventory))
    return "\n".join(lines)


def ctest_listed(build):
    """The test names `ctest -N` lists in `build`."""
    p = subprocess.run(["ctest", "--test-dir", build, "-N"], capture_output=True, text=True)
    if p.returncode != 0:
        raise InventoryError("ctest -N in %s failed:\n%s%s" % (build, p.stdout, p.stderr))
    names = re.findall(r"^\s*Test\s+#\d+: (.+?)\s*$", p.stdout, re.M)
    # gtest_discover_tests names an executable it could not list so.
    not_built = [n for n in names if n.endswith("_NOT_BUILT")]
    if not_built:
        raise InventoryError("not built, so their tests are unknown: %s; build them first"
                             % ", ".join(sorted(not_built)))
    if not names:
        raise InventoryError("ctest -N lists no test in %s; build it with the tests first" % build)
    return names


def pytest_python():
    """An interpreter that has pytest: this one, else Debian's (a script of its
    own, run without the package: processes.python_with's rule, unchecked)."""
    if importlib.util.find_spec("pytest") is not None:
        return sys.executable
    return "/usr/bin/python3"


def pytest_collected(root, python):
    """The node IDs `pytest --collect-only -q tests/launcher` lists from
    `root`, as `mtq test` runs it (so that they are relative to the same
    rootdir)."""
    p = subprocess.run([python, "-m", "pytest", "--collect-only", "-q", LAUNCHER_TESTS],
                       cwd=root, capture_output=True, text=True)
    if p.returncode != 0:
        raise InventoryError("pytest --collect-only failed (exit %d):\n%s%s"
                             % (p.returncode, p.stdout[-4000:], p.stderr[-4000:]))
    # The node IDs, then a blank line and the summary (warnings name tests too).
    ids = p.stdout.split("\n\n", 1)[0].splitlines()
    if not ids or not all("::" in i for i in ids):
        raise InventoryError("pytest --collect-only printed no node IDs:\n" + p.stdout[-4000:])
    return ids


def lines_of(ctest_names, pytest_ids):
    """The inventory's lines: unique and sorted by code point, so that the
    same tests give the same file on any machine and locale."""
    return sorted({"ctest " + n for n in ctest_names} | {"pytest " + i for i in pytest_ids})


def write(path, lines):
    """Writes the inventory; returns (added, removed) against the old one."""
    try:
        old = {"%s %s" % t for t in read_inventory(path)}
    except InventoryError:
        old = set()
    with open(path, "w", encoding="utf-8") as f:
        f.write(HEADER + "".join(line + "\n" for line in lines))
    return sorted(set(lines) - old), sorted(old - set(lines))


def main(argv):
    import argparse
    p = argparse.ArgumentParser(description="check the tests that ran against "
                                "tests/inventory.txt, or --write it")
    p.add_argument("junit", nargs="*", help="CTEST.xml PYTEST.xml (the check)")
    p.add_argument("--inventory", default=os.path.join(ROOT, INVENTORY))
    p.add_argument("--ctest-subset", action="store_true",
                   help="ctest ran with -R: only check that what ran is listed")
    p.add_argument("--write", action="store_true",
                   help="regenerate the inventory from ctest -N and pytest --collect-only")
    p.add_argument("--build", default=os.path.join(ROOT, "build"))
    a = p.parse_args(argv)
    try:
        if a.write:
            lines = lines_of(ctest_listed(a.build), pytest_collected(ROOT, pytest_python()))
            added, removed = write(a.inventory, lines)
            print("%s: %d tests; %d added, %d removed" % (a.inventory, len(lines), len(added),
                                                          len(removed)))
            for line in added:
                print("  + " + line)
            for line in removed:
                print("  - " + line)
            return 0
    except InventoryError as e:
        print("inventory: %s" % e, file=sys.stderr)
        return 1
    if len(a.junit) != 2:
        p.error("the check takes CTEST.xml PYTEST.xml (or --write)")
    msg = report(*check(a.junit[0], a.junit[1], a.inventory, a.ctest_subset), a.inventory)
    if msg:
        print(msg, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
