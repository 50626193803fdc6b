"""mtqlib.cluster: the state file, what still runs of a run folder, `up`
refusing such a folder, the host filter, down and restart on real processes."""
import os
import stat

import pytest

from conftest import cluster_stub, record, wait_until
from mtqlib import cluster, paths
from mtqlib.cluster import (live_processes, load_state, processes_of_host, refuse_if_running,
                            save_state)
from mtqlib.errors import LaunchError
from mtqlib.paths import private_dir
from mtqlib.processes import alive, stop_pids


def test_state_file_round_trip(tmp_path):
    state = {"run_dir": str(tmp_path), "config": "/c.pbtxt", "host": None, "cluster_size": 2,
             "processes": [{"role": "replay", "id": 0, "pid": 4242},
                           {"role": "actor", "id": 1, "host": "box2", "pid": 4243,
                            "stopped": True}]}
    save_state(str(tmp_path), state)
    assert load_state(str(tmp_path)) == state
    assert sorted(os.listdir(tmp_path)) == ["cluster.json"]  # the .tmp was renamed
    # The C++ tests find the pids with the regex "pid": (\d+).
    assert '"pid": 4242' in (tmp_path / "cluster.json").read_text()
    state["processes"].pop()
    save_state(str(tmp_path), state)  # replaces the file
    assert load_state(str(tmp_path)) == state


def test_a_folder_without_state_is_an_error(tmp_path):
    with pytest.raises(LaunchError) as e:
        load_state(str(tmp_path))
    assert e.value.msg == "%s has no cluster.json; was it started with `mtq up`?" % tmp_path
    assert e.value.code == 1


def test_live_processes_are_those_of_the_folder_that_still_run(spawn, tmp_path):
    run = str(tmp_path)
    mine = spawn.sleeper("--run-dir", run)
    stopped = spawn.sleeper("--run-dir", run)
    reused = spawn(["/bin/sleep", "60"])  # a pid reused by a process of no run folder
    gone = spawn(["/bin/true"])
    gone.wait()
    record(run, [{"role": "replay", "id": 0, "pid": mine.pid},
                 {"role": "learner", "id": 0, "pid": stopped.pid, "stopped": True},
                 {"role": "actor", "id": 0, "pid": reused.pid},
                 {"role": "actor", "id": 1, "pid": gone.pid}])
    assert [p["pid"] for p in live_processes(run)] == [mine.pid]
    stop_pids([mine.pid], timeout=5)
    assert live_processes(run) == []


def test_live_processes_of_a_folder_without_a_readable_state(tmp_path):
    assert live_processes(str(tmp_path)) == []
    (tmp_path / "cluster.json").write_text('{"processes": [{"role": "rep')  # cut short
    assert live_processes(str(tmp_path)) == []


def test_refuse_if_running(spawn, tmp_path):
    run = str(tmp_path)
    p = spawn.sleeper(run)
    record(run, [{"role": "replay", "id": 0, "pid": p.pid}])
    with pytest.raises(LaunchError) as e:
        refuse_if_running(run)
    assert e.value.code == 2
    assert e.value.msg == ("%s: replay:0 (pid %d) from an earlier start still running; "
                           "`launch/mtq down --run-dir %s` first" % (run, p.pid, run))
    stop_pids([p.pid], timeout=5)
    refuse_if_running(run)  # nothing runs: no error


def test_up_refuses_a_folder_whose_processes_still_run(spawn, tmp_path, bin_dir, mtq):
    run = tmp_path / "run"
    run.mkdir()
    config = tmp_path / "c.pbtxt"
    config.write_text("run_id: \"x\"\n")
    cluster_stub(bin_dir, {"process": [{"role": "replay", "id": 0}, {"role": "actor", "id": 0}]})
    replay, actor = spawn.sleeper(str(run)), spawn.sleeper(str(run))
    record(run, [{"role": "replay", "id": 0, "pid": replay.pid},
                 {"role": "actor", "id": 0, "pid": actor.pid}])
    before = (run / "cluster.json").read_text()
    r = mtq("up", config, "--run-dir", run, "--detach")
    assert r.returncode == 2, r.stderr
    assert r.stdout == ""
    assert r.stderr == (
        "mtq: error: %s: replay:0 (pid %d), actor:0 (pid %d) from an earlier start still "
        "running; `launch/mtq down --run-dir %s` first\n" % (run, replay.pid, actor.pid, run))
    # Nothing was touched, nothing was stopped.
    assert (run / "cluster.json").read_text() == before
    assert sorted(os.listdir(run)) == ["cluster.json"]
    assert alive(replay.pid) and alive(actor.pid)


def test_up_with_an_invalid_config_starts_nothing(tmp_path, bin_dir, mtq):
    bin_dir("mtq-config", 'echo "c.pbtxt:3: process.role: unknown role \\"pilot\\"" >&2\nexit 1\n')
    run = tmp_path / "run"
    r = mtq("up", tmp_path / "c.pbtxt", "--run-dir", run)
    assert r.returncode == 2
    assert r.stderr == ('c.pbtxt:3: process.role: unknown role "pilot"\n'
                        "mtq: error: invalid config; nothing was started\n")
    assert not run.exists()


def test_processes_of_host():
    c = {"process": [{"role": "replay", "id": 0}, {"role": "actor", "id": 0, "host": "box2"},
                     {"role": "actor", "id": 1, "host": "box2"}]}
    assert processes_of_host(c, None, "c.pbtxt") == c["process"]
    assert processes_of_host(c, "localhost", "c.pbtxt") == c["process"][:1]
    assert processes_of_host(c, "box2", "c.pbtxt") == c["process"][1:]
    with pytest.raises(LaunchError) as e:
        processes_of_host(c, "box3", "c.pbtxt")
    assert e.value.code == 2
    assert e.value.msg == ('c.pbtxt: no process has host "box3" (hosts: box2, localhost); '
                           "nothing was started")


def test_hosts_prints_each_host_and_its_command(bin_dir, mtq):
    cluster_stub(bin_dir, {"process": [{"role": "replay", "id": 0},
                                       {"role": "actor", "id": 3, "host": "box2"}]})
    r = mtq("hosts", "run.pbtxt")
    assert r.returncode == 0, r.stderr
    assert r.stdout == (
        "box2                 actor:3\n"
        "                       launch/mtq up run.pbtxt --host box2 --run-dir RUN\n"
        "localhost            replay:0\n"
        "                       launch/mtq up run.pbtxt --host localhost --run-dir RUN\n")


def test_down_stops_what_the_state_file_lists(spawn, tmp_path, mtq):
    run = tmp_path / "run"
    run.mkdir()
    a, b = spawn.sleeper(str(run)), spawn(["/bin/sleep", "60"])
    record(run, [{"role": "replay", "id": 0, "pid": a.pid},
                 {"role": "actor", "id": 0, "pid": b.pid}])
    r = mtq("down", "--run-dir", run)
    assert (r.returncode, r.stderr) == (0, "")
    assert r.stdout == "mtq: stopped 2 processes of %s\n" % run
    # The launcher saw them die as zombies of ours (not its children): dead.
    assert a.wait(timeout=5) == -15 and b.wait(timeout=5) == -15
    assert all(p["stopped"] for p in load_state(str(run))["processes"])


def test_restart_starts_the_role_anew(spawn, tmp_path, bin_dir, mtq):
    bin_dir("mtq-replay", "exec /bin/sleep 60\n")
    run = tmp_path / "run"
    (run / "logs").mkdir(parents=True)
    old = spawn.sleeper(str(run))
    actor = spawn.sleeper(str(run))
    record(run, [{"role": "replay", "id": 0, "pid": old.pid},
                 {"role": "actor", "id": 0, "pid": actor.pid}])
    r = mtq("restart", "replay:0", "--run-dir", run)
    assert r.returncode == 0, r.stderr
    new = load_state(str(run))["processes"][0]
    spawn.adopt(new["pid"])
    assert r.stdout == "mtq: restarted replay:0 as pid %d\n" % new["pid"]
    assert new["pid"] != old.pid and new["stopped"] is False
    assert old.wait(timeout=5) == -15
    assert wait_until(lambda: alive(new["pid"]))
    assert alive(actor.pid)  # the rest keeps running

    r = mtq("restart", "learner", "--run-dir", run)
    assert (r.returncode, r.stdout) == (1, "")
    assert r.stderr == "mtq: error: no process learner in %s\n" % run
    # The restarted process is on a fresh DDS participant id.
    assert new["participant_id"] not in (None, load_state(str(run))["processes"][1].get(
        "participant_id"))


def test_topic_runs_mtq_topic_on_the_runs_config(tmp_path, bin_dir, mtq):
    bin_dir("mtq-topic", 'echo "$*"\n')
    run = tmp_path / "run"
    run.mkdir()
    r = mtq("topic", "hz", "mtq/transitions", "--run-dir", run, "--seconds", 3)
    assert r.returncode == 1 and "has no config.pbtxt" in r.stderr
    (run / "config.pbtxt").write_text("run_id: \"x\"\n")
    r = mtq("topic", "hz", "mtq/transitions", "--run-dir", run, "--seconds", 3)
    assert r.returncode == 0, r.stderr
    assert r.stdout == "--config %s/config.pbtxt --run-dir %s/tmp --log-level warn --seconds 3 " \
        "--window 100 hz mtq/transitions\n" % (run, run)
    r = mtq("topic", "echo", "mtq/status", "--run-dir", run, "--json", "--field", "state")
    assert r.stdout == "--config %s/config.pbtxt --run-dir %s/tmp --log-level warn --seconds 0 " \
        "--window 100 --json --field state echo mtq/status\n" % (run, run)
    # From a host without the run folder: the config alone.
    r = mtq("topic", "info", "mtq/policy", "--config", run / "config.pbtxt")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("--config %s/config.pbtxt --run-dir /tmp/mtq-topic-" % run)
    assert r.stdout.endswith(" info mtq/policy\n")
    assert mtq("topic", "frobnicate", "--run-dir", run).returncode == 2


def test_current_run(tmp_path, monkeypatch):
    monkeypatch.setattr(paths, "ROOT", str(tmp_path))
    assert paths.current_run("rel") == os.path.abspath("rel")
    with pytest.raises(LaunchError) as e:
        paths.current_run(None)
    assert (e.value.msg, e.value.code) == ("no --run-dir given and no runs/current", 1)
    (tmp_path / "runs" / "r1").mkdir(parents=True)
    os.symlink(tmp_path / "runs" / "r1", tmp_path / "runs" / "current")
    assert paths.current_run(None) == str(tmp_path / "runs" / "r1")


def test_status_snapshot_reads_mtq_status_json(tmp_path, bin_dir):
    bin_dir("mtq-status", 'echo "$*" > %s/argv\n'
                          'echo \'[{"role": "learner", "id": 0}]\'\n' % tmp_path)
    assert cluster.status_snapshot(str(tmp_path), wait_ms=7, expect=3, state="done") == [
        {"role": "learner", "id": 0}]
    assert (tmp_path / "argv").read_text() == (
        "--config %s/config.pbtxt --run-dir %s/tmp --json --wait-ms 7 --log-level error "
        "--expect 3 --state done\n" % (tmp_path, tmp_path))
    bin_dir("mtq-status", "echo 'not json'\n")
    assert cluster.status_snapshot(str(tmp_path)) == []


def test_a_run_folder_is_private_even_where_it_was_there_before(tmp_path):
    # The control: a folder made the ordinary way is open to other users.
    open_dir = tmp_path / "open"
    os.makedirs(open_dir, mode=0o755)
    os.chmod(open_dir, 0o755)
    assert stat.S_IMODE(os.stat(open_dir).st_mode) & 0o077
    private_dir(str(open_dir), ("logs", "data"))
    assert stat.S_IMODE(os.stat(open_dir).st_mode) == 0o700
    assert os.path.isdir(open_dir / "logs") and os.path.isdir(open_dir / "data")
    fresh = tmp_path / "fresh" / "run"
    private_dir(str(fresh))
    assert stat.S_IMODE(os.stat(fresh).st_mode) == 0o700
