"""mtqlib.processes on real processes: alive (zombies count as dead), stop_pids
(SIGTERM to the group, SIGKILL after the timeout), /proc, start_process."""
import os
import subprocess
import sys
import time

import pytest

from conftest import wait_until
from mtqlib.errors import LaunchError
from mtqlib.processes import alive, cmdline, proc_state, start_process, stop_pids
from mtqlib import paths


def test_stop_pids_stops_a_sleeping_process(spawn):
    p = spawn(["/bin/sleep", "60"])
    assert alive(p.pid)
    t0 = time.time()
    stop_pids([p.pid], timeout=5)
    assert time.time() - t0 < 2  # SIGTERM did it; no wait for the SIGKILL
    assert not alive(p.pid)
    assert not os.path.exists("/proc/%d" % p.pid)  # reaped, not left a zombie


def test_stop_pids_kills_what_ignores_sigterm(spawn):
    p = spawn([sys.executable, "-c",
               "import signal, time\n"
               "signal.signal(signal.SIGTERM, signal.SIG_IGN)\n"
               "print('ready', flush=True)\n"
               "time.sleep(60)\n"], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline() == "ready\n"
    t0 = time.time()
    stop_pids([p.pid], timeout=0.3)
    assert time.time() - t0 >= 0.3  # it outlived the SIGTERM
    assert wait_until(lambda: not alive(p.pid))


def test_stop_pids_stops_the_whole_process_group(spawn):
    # A role binary's own children (a shell's sleep) go with it.
    p = spawn(["/bin/sh", "-c", "/bin/sleep 60 & echo $!; wait"], stdout=subprocess.PIPE, text=True)
    child = int(p.stdout.readline())
    assert alive(child)
    stop_pids([p.pid], timeout=5)
    assert wait_until(lambda: not alive(child))


def test_a_zombie_child_is_dead_and_reaped(spawn):
    p = spawn(["/bin/true"])
    assert wait_until(lambda: proc_state(p.pid) == "Z")
    os.kill(p.pid, 0)  # a zombie still takes signals: kill(0) alone would say alive
    assert not alive(p.pid)
    assert proc_state(p.pid) is None  # alive() reaped it


def test_someone_elses_zombie_is_dead(spawn):
    # A process that forks a child that exits at once and never reaps it: a
    # zombie that is not ours, as a detached launcher's processes are to the next one.
    p = spawn([sys.executable, "-c",
               "import os, time\n"
               "pid = os.fork()\n"
               "if pid == 0:\n"
               "    os._exit(0)\n"
               "print(pid, flush=True)\n"
               "time.sleep(60)\n"], stdout=subprocess.PIPE, text=True)
    zombie = int(p.stdout.readline())
    assert wait_until(lambda: proc_state(zombie) == "Z")
    with pytest.raises(ChildProcessError):
        os.waitpid(zombie, os.WNOHANG)
    assert not alive(zombie)
    assert proc_state(zombie) == "Z"  # still there: /proc said dead, nobody reaped it
    assert alive(p.pid)  # its parent runs


def test_a_process_that_is_gone_is_dead(spawn):
    p = spawn(["/bin/true"])
    p.wait()
    assert not alive(p.pid)
    assert cmdline(p.pid) is None
    assert proc_state(p.pid) is None


def test_cmdline_and_state_of_a_running_process(spawn, tmp_path):
    p = spawn.sleeper(str(tmp_path))
    argv = cmdline(p.pid)
    assert str(tmp_path).encode() in argv
    assert argv[0] == sys.executable.encode()
    assert proc_state(p.pid) in ("R", "S")


def test_start_process_runs_the_role_binary_in_its_own_session(spawn, tmp_path, bin_dir):
    bin_dir("mtq-learner", 'echo "$0 $* root=$MTQ_ROOT"\nexec /bin/sleep 60\n')
    run = tmp_path / "run"
    (run / "logs").mkdir(parents=True)
    pid = start_process(str(run), {"role": "learner", "id": 2}, "warn")
    spawn.adopt(pid)
    log = run / "logs" / "learner-2.out"
    assert wait_until(lambda: log.exists() and log.read_text().endswith("\n"))
    assert log.read_text() == "%s/mtq-learner --config %s/config.pbtxt --run-dir %s --id 2 " \
        "--log-level warn root=%s\n" % (bin_dir.path, run, run, paths.ROOT)
    assert os.getsid(pid) == pid  # its group is what stop_pids signals
    stop_pids([pid], timeout=5)
    assert not alive(pid)


def test_start_process_runs_the_binary_the_entry_names(spawn, tmp_path, bin_dir):
    bin_dir("mtq-life-actor", 'echo "$0 $*"\nexec /bin/sleep 60\n')
    run = tmp_path / "run"
    (run / "logs").mkdir(parents=True)
    pid = start_process(str(run), {"role": "actor", "id": 0, "binary": "mtq-life-actor"}, "warn")
    spawn.adopt(pid)
    log = run / "logs" / "actor-0.out"
    assert wait_until(lambda: log.exists() and log.read_text().endswith("\n"))
    assert log.read_text().startswith("%s/mtq-life-actor --config" % bin_dir.path)
    stop_pids([pid], timeout=5)


def test_a_binary_that_is_not_built_is_an_error(bin_dir):
    with pytest.raises(LaunchError) as e:
        start_process("/nonexistent", {"role": "replay", "id": 0})
    assert e.value.msg == "%s/mtq-replay not found; build first (launch/setup.sh)" % bin_dir.path
    assert e.value.code == 1


def test_a_role_without_a_binary_is_a_key_error(bin_dir):
    with pytest.raises(KeyError):
        start_process("/nonexistent", {"role": "pilot", "id": 0})



def test_participant_ids_rotate_and_skip_the_ones_held():
    from mtqlib.processes import PARTICIPANT_IDS, next_participant_id
    state = {"processes": []}
    first = [next_participant_id(state) for _ in range(3)]
    assert first == [20, 21, 22]
    state["processes"] = [{"participant_id": 23}, {"participant_id": 25}]
    assert next_participant_id(state) == 24  # 23 is held
    assert next_participant_id(state) == 26  # so is 25
    # A restarted process never gets its own old id back, nor one of the last
    # starts': the rotation goes on to the end of the range, then wraps.
    state = {"processes": [{"participant_id": PARTICIPANT_IDS.start}],
             "next_participant_id": PARTICIPANT_IDS.stop - 1}
    assert next_participant_id(state) == PARTICIPANT_IDS.stop - 1
    assert next_participant_id(state) == PARTICIPANT_IDS.start + 1


def test_no_free_participant_id_is_an_error():
    from mtqlib.processes import PARTICIPANT_IDS, next_participant_id
    state = {"processes": [{"participant_id": i} for i in PARTICIPANT_IDS]}
    with pytest.raises(LaunchError):
        next_participant_id(state)


def test_start_process_passes_the_participant_id(spawn, tmp_path, bin_dir):
    bin_dir("mtq-replay", 'echo "$*"\nexec /bin/sleep 60\n')
    run = tmp_path / "run"
    (run / "logs").mkdir(parents=True)
    pid = start_process(str(run), {"role": "replay", "id": 0, "participant_id": 42}, "warn")
    spawn.adopt(pid)
    log = run / "logs" / "replay-0.out"
    assert wait_until(lambda: log.exists() and log.read_text().endswith("\n"))
    assert log.read_text().rstrip().endswith("--participant-id 42")
    stop_pids([pid], timeout=5)
