"""mtqlib.lives: the key of a life (one function for the launcher and the
report), the rows of results/lives.jsonl, a life kept rather than rerun, and
the single-life command's argv and exit status through the launcher."""
import glob
import json
import os
import subprocess
import sys

import pytest

from conftest import LAUNCH
from mtqlib.lives import life_key, life_row, run_distributed_life

ROW = {"task": "drawer-close", "method": "mt-qwale", "masking": "off", "seed": 3,
       "success": True, "steps": 120, "steps_to_success": 120, "wall_s": 1.5}


def write_lines(path, lines):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write("".join(lines))


def test_life_key():
    # As mtq-single-life (storage::ResultKey) keys the lives of its plan.
    assert life_key(ROW) == "drawer-close|mt-qwale|off|3"
    assert life_key(dict(ROW, seed=0)) == "drawer-close|mt-qwale|off|0"
    assert life_key({"task": "push", "seed": 1}) == "push|||1"
    assert life_key({}) == "|||"
    # The seed's layout novelty keeps the keys of rows written before novelties.
    assert life_key(dict(ROW, novelty="layout")) == "drawer-close|mt-qwale|off|3"
    assert life_key(dict(ROW, novelty="layout+mass-3")) == "drawer-close|mt-qwale|off|3|layout+mass-3"
    # A discriminator-only reward is its own experiment; the others keep their keys.
    assert life_key(dict(ROW, reward="disc")) == "drawer-close|mt-qwale|off|3|disc"
    assert life_key(dict(ROW, reward="disc", novelty="wind")) == "drawer-close|mt-qwale|off|3|wind|disc"
    assert life_key(dict(ROW, reward="disc+env")) == "drawer-close|mt-qwale|off|3"


def test_life_row_skips_a_cut_line_and_keeps_the_last_row(tmp_path):
    path = str(tmp_path / "results" / "lives.jsonl")
    other = dict(ROW, method="mt-sac-finetune")
    write_lines(path, [json.dumps(ROW) + "\n",
                       '{"task": "drawer-close", "method": "mt-qwale", "masking": "off", "se\n',
                       json.dumps(other) + "\n",
                       "\n",
                       json.dumps(dict(ROW, steps=999)) + "\n",
                       # the last row, cut before its newline
                       '{"task": "drawer-close", "method": "mt-qwale", "masking": "off", '
                       '"seed": 3'])
    assert life_row(str(tmp_path), "drawer-close|mt-qwale|off|3") == dict(ROW, steps=999)
    assert life_row(str(tmp_path), life_key(other)) == other
    assert life_row(str(tmp_path), "drawer-close|mt-qwale|on|3") is None


def test_life_row_without_a_results_file(tmp_path):
    assert life_row(str(tmp_path), life_key(ROW)) is None


def test_a_life_whose_row_is_written_is_kept_not_rerun(tmp_path):
    # Interrupted between the actor's row and the append: no cluster is
    # started (none could be: there is no build), the row is appended.
    run = tmp_path / "lives" / "l0" / "run"
    write_lines(str(run / "results" / "lives.jsonl"), [json.dumps(ROW) + "\n"])
    write_lines(str(run / "metrics" / "learner-0.jsonl"),
                ['{"updates_since_start": 100}\n', '{"updates_since_start": 200}\n', "\n"])
    results = tmp_path / "results" / "lives.jsonl"
    results.parent.mkdir()
    life = {"key": life_key(ROW), "config": "/nonexistent.pbtxt", "run_dir": str(run)}
    row = run_distributed_life(life, str(results), "info", 10)
    assert row == dict(ROW, mode="distributed", sac_updates=200)
    assert results.read_text() == json.dumps(row, separators=(",", ":")) + "\n"


def test_the_key_is_computed_in_one_place():
    sources = glob.glob(os.path.join(LAUNCH, "**", "*.py"), recursive=True) + [
        os.path.join(LAUNCH, "mtq")]
    joins = [p for p in sources if '"|".join' in open(p).read()]
    assert joins == [os.path.join(LAUNCH, "mtqlib", "lives.py")]
    assert '"|".join' in open(joins[0]).read().split("def life_key")[1].split("\ndef ")[0]


def matplotlib_python():
    for py in (sys.executable, "/usr/bin/python3"):
        if os.path.exists(py) and subprocess.run([py, "-c", "import matplotlib"],
                                                 capture_output=True).returncode == 0:
            return py
    return None


def test_report_keeps_one_row_per_life_key(tmp_path):
    py = matplotlib_python()
    if py is None:
        pytest.skip("no matplotlib (python3-matplotlib)")
    rows = [dict(ROW, seed=1, success=False), dict(ROW, seed=2), dict(ROW, seed=1)]
    write_lines(str(tmp_path / "results" / "lives.jsonl"),
                [json.dumps(r) + "\n" for r in rows] + ['{"task": "push", "meth\n'])
    # As `launch/mtq report` runs it: a script, its own folder on sys.path.
    p = subprocess.run([py, os.path.join(LAUNCH, "report.py"), str(tmp_path)],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    summary = (tmp_path / "report" / "summary.md").read_text()
    # Seed 1 twice: its first row counts, as mtq-single-life's resume and
    # merge-lives keep it (a failure here), and seed 2's success.
    assert "2 lives, novelty layout." in summary
    assert "| drawer-close | mt-qwale | off | 2 | 0.50 | 120 | 120 | 120 |" in summary


def test_report_across_novelties_counts_what_the_learners_win_where_frozen_fails(tmp_path):
    py = matplotlib_python()
    if py is None:
        pytest.skip("no matplotlib (python3-matplotlib)")

    def life(method, seed, success, novelty=None):
        r = dict(ROW, method=method, seed=seed, success=success,
                 steps_to_success=100 * (seed + 1) if success else None)
        return r if novelty is None else dict(r, novelty=novelty)
    seed_run = [life("mt-sac-frozen", 0, False), life("mt-qwale", 0, True),
                life("mt-sac-finetune", 0, False), life("mt-sac-frozen", 1, True),
                life("mt-qwale", 1, True), life("mt-sac-finetune", 1, True)]
    heavy_run = [life("mt-sac-frozen", s, s == 1, "layout+mass-3") for s in range(3)] + [
        life("mt-qwale", s, s < 2, "layout+mass-3") for s in range(3)] + [
        life("mt-sac-finetune", s, s == 2, "layout+mass-3") for s in range(3)]
    for name, rows in (("seed", seed_run), ("heavy", heavy_run)):
        write_lines(str(tmp_path / name / "results" / "lives.jsonl"),
                    [json.dumps(r) + "\n" for r in rows])
    out = tmp_path / "report"
    p = subprocess.run([py, os.path.join(LAUNCH, "report.py"), "--novelties", str(out),
                        str(tmp_path / "seed"), str(tmp_path / "heavy")],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    text = (out / "novelty_summary.md").read_text()
    # the seed's layout first; frozen fails seed 0 there, which MT-QWALE wins
    assert "| layout | 2 | 1.00 | 0.50 | 0.50 | 1 | 1 | 0 | 150 | 200 | 200 |" in text
    # frozen fails seeds 0 and 2; MT-QWALE wins 0, fine-tune wins 2
    assert "| layout+mass-3 | 3 | 0.67 | 0.33 | 0.33 | 2 | 1 | 1 | 150 | 300 | 200 |" in text
    assert "| drawer-close | 2 · 1 · 1 (of 2) | 2 · 1 · 1 (of 3) |" in text
    assert (out / "novelty_success.png").stat().st_size > 0


def test_report_of_a_run_still_training_draws_its_curves(tmp_path):
    py = matplotlib_python()
    if py is None:
        pytest.skip("no matplotlib (python3-matplotlib)")
    script = os.path.join(LAUNCH, "report.py")
    p = subprocess.run([py, script, str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 1 and "no metrics" in p.stderr  # nothing to draw
    write_lines(str(tmp_path / "metrics" / "learner-0.jsonl"),
                [json.dumps({"update_step": 10 * i, "critic_loss": 1.0 / (i + 1), "mean_q": i,
                             "alpha": [0.1]}) + "\n" for i in range(5)])
    p = subprocess.run([py, script, str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert "curves only" in p.stdout
    assert (tmp_path / "report" / "learning_curves.png").stat().st_size > 0


def test_report_follow_refuses_a_period_of_zero(mtq, tmp_path):
    r = mtq("report", tmp_path, "--follow", 0)
    assert r.returncode == 2 and "--follow: seconds must be > 0" in r.stderr


def test_single_life_passes_its_options_and_exits_with_the_tools_status(tmp_path, bin_dir, mtq):
    bin_dir("mtq-single-life", 'for a in "$@"; do echo "$a"; done > %s/argv\nexit 7\n' % tmp_path)
    run = tmp_path / "run"
    r = mtq("single-life", "c.pbtxt", "--run-dir", run, "--tasks", "push,reach", "--trials", 2,
            "--masking", "off", "--novelty", "layout+wind", "--jobs", "1", "--no-report")
    assert (r.returncode, r.stdout, r.stderr) == (7, "", "")  # mtq-single-life said why
    assert (tmp_path / "argv").read_text().split("\n")[:-1] == [
        "--config", os.path.abspath("c.pbtxt"), "--run-dir", str(run), "--masking", "off",
        "--log-level", "info", "--tasks", "push,reach", "--trials", "2", "--novelty",
        "layout+wind"]


def test_jobs_run_one_shard_per_process_then_one_unsharded_pass(tmp_path, bin_dir, mtq):
    bin_dir("mtq-single-life", 'echo "$*" >> %s/calls\nexit 0\n' % tmp_path)
    r = mtq("single-life", "c.pbtxt", "--run-dir", tmp_path / "run", "--jobs", "3",
            "--no-report")
    assert r.returncode == 0, r.stderr
    calls = (tmp_path / "calls").read_text().splitlines()
    assert len(calls) == 4
    shards = sorted(c.split("--shard ")[1] for c in calls[:3])
    assert shards == ["0/3 --id 0", "1/3 --id 1", "2/3 --id 2"]
    assert "--shard" not in calls[3]  # the pass that finds every life done
    r = mtq("single-life", "c.pbtxt", "--run-dir", tmp_path / "run", "--jobs", "3",
            "--shard", "0/2")
    assert r.returncode == 2 and "--shard runs one shard" in r.stderr


def test_a_failed_distributed_plan_is_the_tools_error(tmp_path, bin_dir, mtq):
    bin_dir("mtq-single-life", 'echo "mtq-single-life: lockstep_k 0: no plan" >&2\nexit 3\n')
    r = mtq("single-life", "c.pbtxt", "--run-dir", tmp_path / "run", "--distributed")
    assert (r.returncode, r.stdout) == (3, "")
    assert r.stderr == "mtq-single-life: lockstep_k 0: no plan\n"
