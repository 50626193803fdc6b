"""mtqlib.cli: the command line of every subcommand (parsed only), the one
main() that turns a LaunchError into `mtq: error: ...` and an exit status,
and `mtq test` running ctest and these tests."""
import os
import subprocess
import sys

import pytest

from conftest import LAUNCH, MTQ, cluster_stub
from mtqlib import cli, suite
from mtqlib.cli import error_lines, main, parser
from mtqlib.errors import LaunchError
from mtqlib.paths import ROOT

CONFIGS = os.path.join(ROOT, "deploy", "configs")


def parse(*argv):
    return vars(parser().parse_args(list(argv)))


def test_up():
    assert parse("up", "c.pbtxt") == {
        "cmd": "up", "config": "c.pbtxt", "run_dir": None, "detach": False,
        "ready_timeout": 60, "log_level": "info", "host": None, "ssh": False, "insecure": False}
    assert parse("up", "c.pbtxt", "--run-dir", "R", "--detach", "--ready-timeout", "2.5",
                 "--log-level", "warn", "--host", "box2", "--ssh", "--insecure") == {
        "cmd": "up", "config": "c.pbtxt", "run_dir": "R", "detach": True,
        "ready_timeout": 2.5, "log_level": "warn", "host": "box2", "ssh": True, "insecure": True}


def test_add_and_remove():
    assert parse("add", "actor") == {"cmd": "add", "role": "actor", "host": None, "tasks": None,
                                     "id": None, "config": None, "run_dir": None,
                                     "log_level": "info"}
    assert parse("add", "actor", "--host", "box3", "--tasks", "reach,push")["tasks"] == \
        "reach,push"
    assert parse("remove", "actor:4") == {"cmd": "remove", "target": "actor:4", "run_dir": None}


def test_hosts_down_status_restart_report_test():
    assert parse("hosts", "c.pbtxt") == {"cmd": "hosts", "config": "c.pbtxt"}
    assert parse("down") == {"cmd": "down", "run_dir": None}
    assert parse("down", "--run-dir", "R") == {"cmd": "down", "run_dir": "R"}
    assert parse("status") == {"cmd": "status", "run_dir": None, "json": False, "wait_ms": 5000}
    assert parse("status", "--json", "--wait-ms", "3000", "--run-dir", "R") == {
        "cmd": "status", "run_dir": "R", "json": True, "wait_ms": 3000}
    assert parse("restart", "learner:0") == {
        "cmd": "restart", "target": "learner:0", "run_dir": None, "log_level": "info"}
    assert parse("report", "R") == {"cmd": "report", "run_dir": "R", "follow": None}
    assert parse("report", "R", "--follow", "30")["follow"] == 30.0
    assert parse("monitor") == {"cmd": "monitor", "run_dir": None, "config": None,
                                "once": False, "seconds": 2.5}
    assert parse("test") == {"cmd": "test", "jobs": 1, "filter": None}
    assert parse("test", "-j", "2", "-R", "Pipeline") == {"cmd": "test", "jobs": 2,
                                                          "filter": "Pipeline"}
    assert parse("test", "--jobs", "3", "--filter", "X")["jobs"] == 3


def test_demo():
    assert parse("demo") == {
        "cmd": "demo", "config": os.path.join(CONFIGS, "demo.pbtxt"), "run_dir": None,
        "episodes": 3, "timeout": 1800, "keep_per_task": 0,
        "life_tasks": "drawer-open,window-close,window-open", "life_steps": 10000,
        "log_level": "info", "insecure": False}
    assert parse("demo", "--config", "p.pbtxt", "--run-dir", "R", "--episodes", "5",
                 "--timeout", "60", "--keep-per-task", "7500", "--life-tasks", "push",
                 "--life-steps", "0", "--log-level", "debug", "--insecure") == {
        "cmd": "demo", "config": "p.pbtxt", "run_dir": "R", "episodes": 5, "timeout": 60,
        "keep_per_task": 7500, "life_tasks": "push", "life_steps": 0,
        "log_level": "debug", "insecure": True}


def test_single_life():
    assert parse("single-life") == {
        "cmd": "single-life", "config": os.path.join(CONFIGS, "single_life.pbtxt"),
        "run_dir": None, "masking": "both", "tasks": None, "trials": None, "max_steps": None,
        "methods": None, "prior_dir": None, "novelty": None, "distributed": False,
        "insecure": False, "life_timeout": 7200, "lives": None, "per_task": None, "shard": None, "jobs": 0,
        "slurm": None, "slurm_parallel": 0, "no_report": False, "log_level": "info"}
    assert parse("single-life", "s.pbtxt", "--run-dir", "R", "--masking", "off", "--tasks",
                 "push", "--trials", "2", "--max-steps", "3000", "--methods", "mt-qwale",
                 "--prior-dir", "P", "--novelty", "layout+wind", "--distributed",
                 "--life-timeout", "60", "--lives", "H", "--per-task", "3", "--shard", "1/4",
                 "--jobs", "1", "--no-report", "--log-level", "warn") == {
        "cmd": "single-life", "config": "s.pbtxt", "run_dir": "R", "masking": "off",
        "tasks": "push", "trials": 2, "max_steps": 3000, "methods": "mt-qwale",
        "prior_dir": "P", "novelty": "layout+wind", "distributed": True, "insecure": False,
        "life_timeout": 60,
        "lives": "H", "per_task": 3, "shard": "1/4", "jobs": 1, "slurm": None,
        "slurm_parallel": 0, "no_report": True, "log_level": "warn"}


def test_hard_lives_and_merge_lives():
    assert parse("hard-lives", "--run-dir", "R") == {
        "cmd": "hard-lives", "config": os.path.join(CONFIGS, "hard_lives.pbtxt"),
        "run_dir": "R", "prior_dir": os.path.join(ROOT, "deploy", "prior"), "hard_lives": None,
        "trials": None, "max_steps": None, "masking": "off", "tasks": None, "methods": None,
        "per_task": None, "rescreen": False, "disc_only": False, "screen_only": False,
        "jobs": 0, "slurm": None,
        "slurm_parallel": 0, "no_report": False, "log_level": "info"}
    assert parse("merge-lives", "D", "A", "B") == {"cmd": "merge-lives", "dest": "D",
                                                   "sources": ["A", "B"]}


def test_pipeline():
    assert parse("pipeline", "--run-dir", "R") == {
        "cmd": "pipeline", "run_dir": "R",
        "pretrain_config": os.path.join(CONFIGS, "pretrain_long.pbtxt"),
        "config": os.path.join(CONFIGS, "single_life.pbtxt"), "masking": "both", "tasks": None,
        "trials": None, "max_steps": None, "methods": None, "timeout": 7200,
        "prior_keep_per_task": 7500, "distributed": False, "life_timeout": 7200,
        "log_level": "info", "insecure": False}
    assert parse("pipeline", "--run-dir", "R", "--masking", "on", "--trials", "2",
                 "--max-steps", "12000", "--prior-keep-per-task", "0",
                 "--distributed")["prior_keep_per_task"] == 0


def test_protocol():
    assert parse("protocol", "run") == {"cmd": "protocol", "action": "run", "protocol": None,
                                        "jobs": None, "one_leg": False}
    assert parse("protocol", "status", "--protocol", "P")["protocol"] == "P"


def test_every_subcommand_has_a_command():
    names = set(parser()._subparsers._group_actions[0].choices)
    assert names == set(cli.COMMANDS) == {"up", "hosts", "down", "status", "restart", "topic", "demo",
                                          "test", "single-life", "report", "protocol", "pipeline",
                                          "monitor",
                                          "security", "add", "remove", "hard-lives",
                                          "merge-lives", "lives-status"}


@pytest.mark.parametrize("argv", [[], ["fly"], ["up"], ["hosts"], ["restart"], ["report"],
                                  ["protocol"], ["protocol", "fly"], ["pipeline"], ["single-life", "--masking", "maybe"],
                                  ["status", "--wait-ms", "soon"], ["test", "-j", "x"],
                                  ["down", "--bogus"]])
def test_bad_command_lines_exit_2(argv, capsys):
    with pytest.raises(SystemExit) as e:
        parser().parse_args(argv)
    assert e.value.code == 2
    assert capsys.readouterr().err.startswith("usage: mtq")


def test_main_prints_the_error_and_exits_with_its_code(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["down", "--run-dir", str(tmp_path)])
    assert e.value.code == 1
    out, err = capsys.readouterr()
    assert out == ""
    assert err == "mtq: error: %s has no cluster.json; was it started with `mtq up`?\n" % tmp_path


def test_main_exit_code_2_of_an_invalid_config(tmp_path, bin_dir, capsys):
    bin_dir("mtq-config", 'echo "c.pbtxt:1: bad" >&2\nexit 1\n')
    with pytest.raises(SystemExit) as e:
        main(["hosts", str(tmp_path / "c.pbtxt")])
    assert e.value.code == 2
    # mtq-config's own message (file:line: field), then the launcher's.
    assert capsys.readouterr().err == ("c.pbtxt:1: bad\n"
                                       "mtq: error: invalid config; nothing was started\n")


def test_main_exits_0_when_the_command_succeeds(bin_dir, capsys):
    cluster_stub(bin_dir, {"process": [{"role": "replay", "id": 0}]})
    with pytest.raises(SystemExit) as e:
        main(["hosts", "c.pbtxt"])
    assert e.value.code is None  # sys.exit(None): status 0
    assert capsys.readouterr().out.startswith("localhost            replay:0\n")


def test_a_missing_binary_is_exit_1(bin_dir, capsys):
    with pytest.raises(SystemExit) as e:
        main(["hosts", "c.pbtxt"])
    assert e.value.code == 1
    assert capsys.readouterr().err == (
        "mtq: error: %s/mtq-config not found; build first (launch/setup.sh)\n" % bin_dir.path)


def test_an_error_raised_while_another_unwinds_prints_both():
    # A `down` in a finally that fails too: die() printed both, oldest first.
    try:
        try:
            raise LaunchError("not ready after 60 s: replay:0")
        finally:
            raise LaunchError("still running: [12]", 3)
    except LaunchError as e:
        assert e.code == 3
        assert error_lines(e) == ["mtq: error: not ready after 60 s: replay:0",
                                  "mtq: error: still running: [12]"]
    # A RuntimeError turned into the command's error: only that one prints.
    try:
        try:
            raise RuntimeError("replay:0 died")
        except RuntimeError as r:
            raise LaunchError(str(r))
    except LaunchError as e:
        assert error_lines(e) == ["mtq: error: replay:0 died"]
    assert error_lines(LaunchError(None, 7)) == []


def test_launch_error_is_not_a_runtime_error():
    # The commands catch RuntimeError to take their cluster down and turn it
    # into their own message; a LaunchError must pass through them.
    assert not issubclass(LaunchError, (RuntimeError, OSError, ValueError, KeyboardInterrupt))


def test_the_entry_point_runs_from_anywhere(tmp_path):
    p = subprocess.run([sys.executable, MTQ, "--help"], capture_output=True, text=True,
                       cwd=str(tmp_path))
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("usage: mtq [-h]\n")
    assert "mtq: the one launcher of mtqwale." in p.stdout
    assert "launch/mtq pipeline --run-dir RUN" in p.stdout


def fake_root(tmp_path, monkeypatch, test_body, inventory="pytest test_one.py::test_one\n"):
    """A repository for `mtq test`: a build/ with a CMakeCache.txt, a ctest on
    PATH that writes $CTEST_JUNIT (no tests) to its --output-junit file, unless
    $CTEST_NO_JUNIT, and exits with $CTEST_RC, one launcher test with `test_body`,
    and the tests/inventory.txt that lists what runs."""
    root = tmp_path / "root"
    (root / "build").mkdir(parents=True)
    (root / "build" / "CMakeCache.txt").write_text("")
    (root / "build" / "tests").mkdir()
    (root / "build" / "tests" / "some_test").write_text("")  # the test binaries are built
    tests = root / "tests" / "launcher"
    tests.mkdir(parents=True)
    (tests / "test_one.py").write_text("def test_one():\n    " + test_body + "\n")
    (tests / "pytest.ini").write_text("[pytest]\naddopts = -p no:cacheprovider\n")
    (root / "tests" / "inventory.txt").write_text(inventory)
    bin_ = tmp_path / "ctest-bin"
    bin_.mkdir()
    (bin_ / "ctest").write_text(
        '#!/bin/sh\necho "ctest $*"\n'
        'while [ $# -gt 0 ]; do\n'
        '  if [ "$1" = --output-junit ] && [ -z "$CTEST_NO_JUNIT" ]; then\n'
        '    printf "%s" "${CTEST_JUNIT:-<testsuite tests=\\"0\\"/>}" > "$2"; fi\n'
        '  shift\ndone\nexit ${CTEST_RC:-0}\n')
    (bin_ / "ctest").chmod(0o755)
    monkeypatch.setattr(suite, "ROOT", str(root))
    monkeypatch.setenv("PATH", "%s:%s" % (bin_, os.environ["PATH"]))
    return root


def test_mtq_test_builds_the_tests_when_only_the_programs_are_built(tmp_path, monkeypatch,
                                                                     capfd):
    root = fake_root(tmp_path, monkeypatch, "assert True")
    (root / "build" / "tests" / "some_test").unlink()
    cmake = tmp_path / "ctest-bin" / "cmake"
    for rc, ok in ((0, True), (2, False)):
        cmake.write_text('#!/bin/sh\necho "cmake $*"\nexit %d\n' % rc)
        cmake.chmod(0o755)
        if ok:
            assert suite.cmd_test(parser().parse_args(["test"])) is None
        else:
            with pytest.raises(LaunchError, match="the build failed; nothing was tested"):
                suite.cmd_test(parser().parse_args(["test"]))
        out = capfd.readouterr().out
        assert "cmake --build %s" % (root / "build") in out
        assert ("ctest --test-dir" in out) == ok
    # Built (the positive control above): no build step.
    (root / "build" / "tests" / "some_test").write_text("")
    assert suite.cmd_test(parser().parse_args(["test"])) is None
    assert "cmake --build" not in capfd.readouterr().out


def test_mtq_test_runs_ctest_and_the_launcher_tests(tmp_path, monkeypatch, capfd):
    fake_root(tmp_path, monkeypatch, "assert True")
    assert suite.cmd_test(parser().parse_args(["test", "-j", "2", "-R", "Pipe"])) is None
    out = capfd.readouterr().out
    build = "%s/root/build" % tmp_path
    assert ("ctest --test-dir %s --output-on-failure --no-tests=error -j 2 --output-junit "
            "%s/ctest-junit.xml -R Pipe\n" % (build, build)) in out
    assert ("mtq: launcher unit tests: %s -m pytest -q -rs --junitxml=%s/pytest-junit.xml "
            "tests/launcher\n" % (sys.executable, build)) in out
    assert "1 passed" in out
    assert "mtq: skip check: no skipped test outside tests/allowed_skips.txt\n" in out
    assert ("mtq: inventory check: the tests that ran are those tests/inventory.txt lists "
            "(ctest: the -R subset)\n") in out


@pytest.mark.parametrize("ctest_rc,body,msg,code", [
    ("8", "assert True", "ctest (exit 8) failed", 8),
    ("0", "assert False", "the launcher unit tests (pytest, exit 1) failed", 1)])
def test_mtq_test_fails_when_either_fails(tmp_path, monkeypatch, capfd, ctest_rc, body, msg, code):
    fake_root(tmp_path, monkeypatch, body)
    monkeypatch.setenv("CTEST_RC", ctest_rc)
    with pytest.raises(LaunchError) as e:
        suite.cmd_test(parser().parse_args(["test"]))
    assert (e.value.msg, e.value.code) == (msg, code)


CTEST_SKIP = ('<testsuite tests="1"><testcase name="A.B" status="notrun">'
              '<skipped message="SKIP_REGULAR_EXPRESSION_MATCHED"/><system-out>'
              'a.cc:3: Skipped\nneeds podman\n[  SKIPPED ] A.B (0 ms)\n</system-out>'
              '</testcase></testsuite>')


@pytest.mark.parametrize("ctest_rc,body,msg,code", [
    ("0", "assert True", "the skip check (above) failed", 1),
    ("8", "assert True", "ctest (exit 8) and the skip check (above) failed", 8),
    ("0", "assert False",
     "the launcher unit tests (pytest, exit 1) and the skip check (above) failed", 1)])
def test_mtq_test_fails_on_a_skip_the_allow_list_lacks(tmp_path, monkeypatch, capfd, ctest_rc,
                                                       body, msg, code):
    root = fake_root(tmp_path, monkeypatch, body, "ctest A.B\npytest test_one.py::test_one\n")
    monkeypatch.setenv("CTEST_RC", ctest_rc)
    monkeypatch.setenv("CTEST_JUNIT", CTEST_SKIP)
    with pytest.raises(LaunchError) as e:
        suite.cmd_test(parser().parse_args(["test"]))
    assert (e.value.msg, e.value.code) == (msg, code)
    assert "  ctest A.B: needs podman" in capfd.readouterr().err
    (root / "tests" / "allowed_skips.txt").write_text("ctest A.B needs podman\n")
    if ctest_rc == "0" and body == "assert True":
        assert suite.cmd_test(parser().parse_args(["test"])) is None


def test_mtq_test_fails_without_ctests_junit_file(tmp_path, monkeypatch, capfd):
    root = fake_root(tmp_path, monkeypatch, "assert True")
    (root / "build" / "ctest-junit.xml").write_text("<testsuite/>")  # an earlier run's: removed
    monkeypatch.setenv("CTEST_NO_JUNIT", "1")
    with pytest.raises(LaunchError) as e:
        suite.cmd_test(parser().parse_args(["test"]))
    assert (e.value.msg, e.value.code) == (
        "the skip check (above) and the inventory check (above) failed", 1)
    err = capfd.readouterr().err
    assert "mtq: skip check: ctest JUnit file %s/ctest-junit.xml is missing" % (
        root / "build") in err
    assert "mtq: inventory check: ctest JUnit file %s/ctest-junit.xml is missing" % (
        root / "build") in err


CTEST_RAN_A_B = '<testsuite tests="1"><testcase name="A.B" status="run"/></testsuite>'


@pytest.mark.parametrize("inventory,ctest_junit,listed", [
    ("ctest A.B\nctest Gone.Test\npytest test_one.py::test_one\n", CTEST_RAN_A_B,
     "1 test(s) in tests/inventory.txt did not run:\n  ctest Gone.Test\n"),
    ("pytest test_one.py::test_one\n", CTEST_RAN_A_B,
     "1 test(s) ran that tests/inventory.txt does not list:\n  ctest A.B\n"),
    ("ctest A.B\n", CTEST_RAN_A_B,
     "1 test(s) ran that tests/inventory.txt does not list:\n"
     "  pytest test_one::test_one (JUnit's classname::name)\n")],
    ids=["missing", "unlisted-ctest", "unlisted-pytest"])
def test_mtq_test_fails_when_the_tests_that_ran_are_not_the_inventorys(
        tmp_path, monkeypatch, capfd, inventory, ctest_junit, listed):
    root = fake_root(tmp_path, monkeypatch, "assert True", inventory)
    monkeypatch.setenv("CTEST_JUNIT", ctest_junit)
    with pytest.raises(LaunchError) as e:
        suite.cmd_test(parser().parse_args(["test"]))
    assert (e.value.msg, e.value.code) == ("the inventory check (above) failed", 1)
    err = capfd.readouterr().err
    assert listed in err
    assert "python3 launch/mtqlib/inventory.py --write" in err
    # The control: the same run against the inventory of what ran passes.
    (root / "tests" / "inventory.txt").write_text("ctest A.B\npytest test_one.py::test_one\n")
    assert suite.cmd_test(parser().parse_args(["test"])) is None


def test_mtq_test_with_a_filter_checks_only_that_the_ctest_tests_that_ran_are_listed(
        tmp_path, monkeypatch, capfd):
    fake_root(tmp_path, monkeypatch, "assert True",
              "ctest A.B\nctest Other.Test\npytest test_one.py::test_one\n")
    monkeypatch.setenv("CTEST_JUNIT", CTEST_RAN_A_B)
    assert suite.cmd_test(parser().parse_args(["test", "-R", "A"])) is None
    with pytest.raises(LaunchError) as e:  # the whole suite misses Other.Test
        suite.cmd_test(parser().parse_args(["test"]))
    assert e.value.msg == "the inventory check (above) failed"
    assert "  ctest Other.Test\n" in capfd.readouterr().err


PYTEST_PYTHON = """
import sys
sys.path.insert(0, sys.argv[1])
from mtqlib import suite
from mtqlib.errors import LaunchError
suite.DEBIAN_PYTHON = sys.argv[2]
try:
    print(suite.pytest_python())
except LaunchError as e:
    print(e.msg, e.code)
"""


def pytest_python_without_site(debian):
    """pytest_python() in an interpreter that cannot import pytest (-I -S: no
    site-packages), with `debian` as the fallback."""
    return subprocess.run([sys.executable, "-I", "-S", "-c", PYTEST_PYTHON, LAUNCH, debian],
                          capture_output=True, text=True, check=True).stdout


def test_mtq_test_without_pytest_says_what_to_install(tmp_path):
    assert pytest_python_without_site(str(tmp_path / "python3")) == (
        "python3 cannot import pytest; install python3-pytest (launch/setup.sh installs it) 1\n")


def test_mtq_test_finds_debians_pytest():
    # The interpreter running these tests has pytest (with its site-packages):
    # as the fallback, it is taken.
    assert pytest_python_without_site(sys.executable) == sys.executable + "\n"


def test_mtq_test_without_a_build(tmp_path, monkeypatch):
    monkeypatch.setattr(suite, "ROOT", str(tmp_path))
    with pytest.raises(LaunchError) as e:
        suite.cmd_test(parser().parse_args(["test"]))
    assert (e.value.msg, e.value.code) == ("no build/; run launch/setup.sh first", 1)
