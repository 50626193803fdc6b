"""Skips that CI can see: `mtq test` reads the JUnit files of ctest and pytest
and fails on any skipped test that the allow-list (tests/allowed_skips.txt)
does not name with a matching reason.

What counts as a skip:
  ctest:  a <testcase> whose status is not "run" or "fail": "notrun" (a
          GTEST_SKIP, which gtest_discover_tests turns into a ctest skip with
          SKIP_REGULAR_EXPRESSION "[  SKIPPED ]"; SKIP_RETURN_CODE; an
          executable ctest could not find) and "disabled". The reason of a
          GTEST_SKIP is its message, read from the test's output after
          "file:line: Skipped"; otherwise the output's last line.
  pytest: a <testcase> with a <skipped> child: pytest.skip, skipif, a module
          skipped at collection, and xfail (a test that did not have to pass).

Self-contained (no launcher imports), so that CI can also run it on its own:
  python3 launch/mtqlib/skips.py CTEST.xml PYTEST.xml [--allow FILE]
"""
import os
import re
import sys
import xml.etree.ElementTree as ET

# A GTEST_SKIP in the test's output: "path:line: Skipped", the message (any
# number of lines, possibly none), then "[  SKIPPED ] Suite.Test (n ms)".
_GTEST_SKIP = re.compile(r"^[^\n]*:\d+: Skipped\n(.*?)^\[  SKIPPED \] ", re.M | re.S)
_MAX_REASON = 300


class Skip:
    """One skipped test: runner ("ctest" or "pytest"), test id, reason, and
    how the runner marked it (`how`: ctest's <skipped message>, pytest's type)."""

    def __init__(self, runner, test, reason, how=""):
        self.runner, self.test, self.reason, self.how = runner, test, reason, how

    def __str__(self):
        how = " [%s]" % self.how if self.how else ""
        return "%s %s: %s%s" % (self.runner, self.test, self.reason or "(no reason given)", how)

    def __repr__(self):
        return "Skip(%r, %r, %r, %r)" % (self.runner, self.test, self.reason, self.how)


class SkipCheckError(Exception):
    """A JUnit file or the allow-list could not be read."""


def _one_line(text):
    text = " ".join(text.split())
    return text if len(text) <= _MAX_REASON else text[:_MAX_REASON - 3] + "..."


def _parse(path, what):
    if not os.path.exists(path):
        raise SkipCheckError("%s JUnit file %s is missing (did %s run to the end?)"
                             % (what, path, what))
    try:
        return ET.parse(path).getroot()
    except (ET.ParseError, OSError) as e:
        raise SkipCheckError("%s JUnit file %s is unreadable: %s" % (what, path, e))


def _testcases(root, path, what):
    if root.tag not in ("testsuite", "testsuites"):
        raise SkipCheckError("%s JUnit file %s: root element <%s>, not <testsuite>"
                             % (what, path, root.tag))
    return list(root.iter("testcase"))


def ctest_reason(output, marker):
    """The reason of a ctest skip from the test's output and ctest's marker."""
    found = _GTEST_SKIP.findall(output or "")
    if found:
        return _one_line(found[-1])
    lines = [l for l in (output or "").splitlines() if l.strip()]
    if lines:
        return _one_line(lines[-1])
    return _one_line(marker or "")


def ctest_skips(path):
    """The skips in ctest's --output-junit file (ctest 3.21+)."""
    skips = []
    for tc in _testcases(_parse(path, "ctest"), path, "ctest"):
        status = tc.get("status", "")
        if status in ("run", "fail"):
            continue
        skipped = tc.find("skipped")
        marker = skipped.get("message", "") if skipped is not None else ""
        if status == "disabled":
            reason, marker = "disabled (the test's DISABLED property)", "disabled"
        else:
            reason = ctest_reason(tc.findtext("system-out") or "", marker)
        skips.append(Skip("ctest", tc.get("name", "?"), reason, marker or status))
    return skips


def pytest_id(tc):
    """classname::name (classname is the module's dotted path from pytest's
    rootdir, with the class if any); a module skipped whole has no classname."""
    cls, name = tc.get("classname", ""), tc.get("name", "?")
    return "%s::%s" % (cls, name) if cls else name


def pytest_skips(path):
    """The skips in pytest's --junitxml file."""
    skips = []
    for tc in _testcases(_parse(path, "pytest"), path, "pytest"):
        skipped = tc.find("skipped")
        if skipped is None:
            continue
        kind = skipped.get("type", "")
        reason = skipped.get("message", "")
        if reason == "collection skipped":
            # ('/path/test_x.py', 3, 'Skipped: why')
            m = re.search(r"Skipped: (.*?)['\"]?\)?\s*$", skipped.text or "", re.S)
            reason, kind = (m.group(1) if m else skipped.text or ""), "collection skipped"
        if kind == "pytest.xfail":
            reason = "xfail: " + reason
        skips.append(Skip("pytest", pytest_id(tc), _one_line(reason), kind))
    return skips


class Allowed:
    """One line of the allow-list: RUNNER TEST REASON."""

    def __init__(self, runner, test, reason, where):
        self.runner, self.test, self.reason, self.where = runner, test, reason, where
        self._test = re.compile("".join(".*" if c == "*" else re.escape(c) for c in test) + r"\Z")
        try:
            self._reason = re.compile(reason)
        except re.error as e:
            raise SkipCheckError("%s: reason %r is not a regular expression: %s"
                                 % (where, reason, e))

    def matches(self, skip):
        return (skip.runner == self.runner and self._test.match(skip.test) is not None
                and self._reason.fullmatch(skip.reason) is not None)


def read_allowed(path):
    """The allow-list; a missing file is an empty list."""
    if not os.path.exists(path):
        return []
    allowed = []
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise SkipCheckError("allow-list %s is unreadable: %s" % (path, e))
    for n, line in enumerate(lines, 1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        where = "%s:%d" % (path, n)
        parts = line.split(None, 2)
        if len(parts) < 3 or parts[0] not in ("ctest", "pytest"):
            raise SkipCheckError("%s: want `ctest|pytest TEST REASON`, got %r" % (where, line))
        allowed.append(Allowed(parts[0], parts[1], parts[2].strip(), where))
    return allowed


def check(ctest_junit, pytest_junit, allow_list):
    """(unlisted skips, problems): the skips no allow-list line covers, and
    the JUnit files that are missing or unreadable (each a failure too)."""
    problems, skips = [], []
    for reader, path in ((ctest_skips, ctest_junit), (pytest_skips, pytest_junit)):
        try:
            skips += reader(path)
        except SkipCheckError as e:
            problems.append(str(e))
    try:
        allowed = read_allowed(allow_list)
    except SkipCheckError as e:
        problems.append(str(e))
        allowed = []
    return [s for s in skips if not any(a.matches(s) for a in allowed)], problems


def report(unlisted, problems, allow_list):
    """The message for a failed check; None where it passed."""
    if not unlisted and not problems:
        return None
    lines = []
    if unlisted:
        lines.append("%d skipped test(s) not in %s (each needs `RUNNER TEST REASON` there, or "
                     "what it lacks installed):" % (len(unlisted), allow_list))
        lines += ["  " + str(s) for s in unlisted]
    lines += problems
    return "\n".join(lines)


def main(argv):
    import argparse
    p = argparse.ArgumentParser(description="fail on skipped tests the allow-list does not name")
    p.add_argument("ctest_junit")
    p.add_argument("pytest_junit")
    p.add_argument("--allow", default=os.path.join(
        os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
        "tests", "allowed_skips.txt"))
    a = p.parse_args(argv)
    msg = report(*check(a.ctest_junit, a.pytest_junit, a.allow), a.allow)
    if msg:
        print(msg, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
