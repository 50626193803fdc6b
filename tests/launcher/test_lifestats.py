"""The single-life statistics (mtqlib/lifestats.py) against values worked out
by hand or printed in textbooks, the merge of rows from several runs, and
lives on every core through the real mtq-single-life."""
import glob
import json
import os
import subprocess

import pytest

from conftest import MTQ, REPO
from mtqlib import lifestats


def test_wilson_interval():
    lo, hi = lifestats.wilson(5, 10)
    assert (round(lo, 4), round(hi, 4)) == (0.2366, 0.7634)
    assert lifestats.wilson(0, 10)[0] == 0 and round(lifestats.wilson(0, 10)[1], 4) == 0.2775
    assert lifestats.wilson(10, 10)[1] == pytest.approx(1.0)
    # n = 100 at p = 0.5: about +-0.10, the power the benchmark asks of each method
    lo, hi = lifestats.wilson(50, 100)
    assert 0.095 < (hi - lo) / 2 < 0.1
    with pytest.raises(ValueError):
        lifestats.wilson(1, 0)
    with pytest.raises(ValueError):
        lifestats.wilson(3, 2)


def test_exact_mcnemar():
    assert lifestats.mcnemar(4, 2) == pytest.approx(0.6875)  # 2 * (1 + 6 + 15) / 64
    assert lifestats.mcnemar(2, 4) == lifestats.mcnemar(4, 2)
    assert lifestats.mcnemar(10, 0) == pytest.approx(2 / 1024)
    assert lifestats.mcnemar(0, 0) == 1.0
    assert lifestats.mcnemar(3, 3) == 1.0


def test_wilcoxon_signed_rank():
    # All ten positive: the one most extreme arrangement of 2^10, both tails.
    w, p = lifestats.wilcoxon(list(range(1, 11)))
    assert w == 55 and p == pytest.approx(2 / 1024)
    # Alternating signs: W+ = 25 of 55, no evidence.
    assert lifestats.wilcoxon([1, -2, 3, -4, 5, -6, 7, -8, 9, -10])[1] > 0.8
    # Ties: |d| = 1, 1, 1, 2 have ranks 2, 2, 2, 4; W+ = 8 of 10; of the 16 sign
    # patterns those with W+ <= 2 or >= 8 are 4 + 4: p = 0.5.
    w, p = lifestats.wilcoxon([1, 1, -1, 2])
    assert w == 8 and p == pytest.approx(0.5)
    # Zeros are dropped; nothing left is no evidence.
    assert lifestats.wilcoxon([0, 0]) == (0.0, 1.0)
    # n > 25: the normal approximation, close to the exact tail at the border.
    d = [x if x % 4 else -x for x in range(1, 26)]
    exact = lifestats.wilcoxon(d)[1]
    approx = lifestats.wilcoxon(d + [26])[1]
    assert 0.01 < exact < 0.2 and abs(approx - exact) < 0.05
    assert lifestats.wilcoxon(list(range(1, 31)))[1] < 1e-5


def test_bootstrap_median_brackets_the_median():
    xs = list(range(1, 100))
    lo, hi = lifestats.bootstrap_median(xs)
    assert lo < 50 < hi and hi - lo < 30
    assert lifestats.bootstrap_median([7]) == (7, 7)
    assert lifestats.bootstrap_median(xs, seed=3) == lifestats.bootstrap_median(xs, seed=3)


def row(method, seed, success, steps, task="push"):
    return {"task": task, "method": method, "masking": "off", "seed": seed,
            "success": success, "steps": steps, "steps_to_success": steps if success else None}


def test_survival_counts_failures_as_never_succeeded():
    rows = [row("a", 1, True, 10), row("a", 2, True, 100), row("a", 3, False, 1000)]
    assert lifestats.survival(rows, [5, 10, 50, 100, 1000]) == [0, 1 / 3, 1 / 3, 2 / 3, 2 / 3]
    assert lifestats.survival([], [1, 2]) == [0.0, 0.0]


def test_comparison_pairs_the_same_lives_only():
    rows = [row("q", 1, True, 100), row("f", 1, True, 400),   # both: ratio 0.25
            row("q", 2, True, 300), row("f", 2, False, 1000),  # q wins
            row("q", 3, False, 1000), row("f", 3, False, 1000),
            row("q", 4, True, 50),                            # f never ran it: not paired
            row("q", 5, True, 200), row("f", 5, True, 100)]   # ratio 2
    c = lifestats.comparison(rows, "q", "f")
    assert c["lives"] == 4
    assert (c["wins_a"], c["wins_b"], c["success_a"], c["success_b"]) == (1, 0, 3, 2)
    assert c["p_mcnemar"] == 1.0
    assert c["both_solved"] == 2
    assert c["median_ratio"] == pytest.approx((0.25 + 2) / 2)


def write_rows(run, name, rows):
    os.makedirs(os.path.join(run, "results"), exist_ok=True)
    with open(os.path.join(run, "results", name), "w") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")


def test_merge_lives_keeps_each_life_once_and_reports_conflicts(tmp_path):
    dest, a, b, c = (str(tmp_path / n) for n in "dabc")
    write_rows(dest, "lives.jsonl", [row("q", 1, True, 100)])
    with open(os.path.join(dest, "results", "lives.jsonl"), "a") as f:
        f.write('{"task": "push", "meth')  # a row a kill cut: the next one on a line of its own
    write_rows(a, "lives-0-of-2.jsonl", [row("q", 1, True, 100), row("q", 2, False, 900)])
    write_rows(a, "lives-1-of-2.jsonl", [row("f", 1, True, 300)])
    write_rows(b, "lives.jsonl", [row("q", 2, True, 50), row("f", 3, False, 900)])
    p = subprocess.run([MTQ, "merge-lives", dest, a, b], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 1, p.stderr  # a conflict: said, and the exit code says so
    assert "3 rows added, 2 already there (1 with another outcome), 0 of another setup" in p.stdout
    assert "push|q|off|2: kept False after 900 steps" in p.stdout
    with open(os.path.join(dest, "results", "lives.jsonl")) as f:
        lines = f.read().splitlines()
    assert lines[1] == '{"task": "push", "meth'  # the cut row alone on its line
    keys = [(r["method"], r["seed"]) for r in map(json.loads, lines[:1] + lines[2:])]
    assert sorted(keys) == [("f", 1), ("f", 3), ("q", 1), ("q", 2)]
    p = subprocess.run([MTQ, "merge-lives", dest, a], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 0 and "0 rows added, 3 already there (0 with" in p.stdout
    # Rows of another prior are refused, the others merged.
    write_rows(c, "lives.jsonl", [dict(row("q", 7, True, 10), prior="0badc0de"),
                                  row("q", 8, True, 10)])
    p = subprocess.run([MTQ, "merge-lives", dest, c], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 1
    assert "1 rows added, 0 already there (0 with another outcome), 1 of another setup" in \
        p.stdout


def test_lives_on_every_core_run_each_life_once(tmp_path):
    """launch/mtq single-life --jobs 2 with the real binary and the shipped
    prior: frozen lives of 200 steps in two shard processes, each row once;
    a rerun runs nothing."""
    binary = os.path.join(os.environ.get("MTQ_BIN", os.path.join(REPO, "build", "bin")),
                          "mtq-single-life")
    assert os.path.exists(binary), "build first: %s is missing" % binary
    run = str(tmp_path / "run")
    argv = [MTQ, "single-life", os.path.join(REPO, "deploy", "configs", "hard_lives.pbtxt"),
            "--run-dir", run, "--tasks", "push,drawer-open", "--trials", "3", "--max-steps",
            "200", "--methods", "mt-sac-frozen", "--masking", "off", "--jobs", "2",
            "--no-report", "--log-level", "warn"]
    p = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    files = sorted(os.path.basename(f) for f in glob.glob(os.path.join(run, "results", "*")))
    assert files == ["lives-0-of-2.jsonl", "lives-1-of-2.jsonl"]
    keys = []
    for f in files:
        with open(os.path.join(run, "results", f)) as fh:
            keys += [(r["task"], r["seed"]) for r in map(json.loads, fh)]
    assert sorted(keys) == sorted((t, 100000 + i) for t in ("push", "drawer-open")
                                  for i in range(3))
    assert os.path.exists(os.path.join(run, "logs", "single-life-1.log"))
    p = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    assert p.stdout.count("done: 0 lives run") == 3, p.stdout


def test_the_report_of_a_hard_set_is_of_the_lives_run_with_the_screen_beside(tmp_path):
    """RUN/hard_lives.jsonl: the screen's table from its header; the tables of
    the lives a learner ran, not of every frozen screen row; the paired test."""
    run = str(tmp_path)
    header = {"hard_lives": 1, "prior": "00c0ffee", "novelty": "layout", "max_steps": 1000,
              "screened": {"push": 4}, "failed": {"push": 3}, "lives": 3}
    with open(os.path.join(run, "hard_lives.jsonl"), "w") as f:
        f.write(json.dumps(header) + "\n")
        for seed in (1, 2, 3):
            f.write(json.dumps({"task": "push", "seed": seed, "masking": "off"}) + "\n")
    rows = [row("mt-sac-frozen", s, s == 4, 1000 if s != 4 else 30) for s in (1, 2, 3, 4)]
    rows += [row("mt-qwale", 1, True, 200), row("mt-sac-finetune", 1, False, 1000),
             row("mt-qwale", 2, True, 300), row("mt-sac-finetune", 2, True, 900)]
    write_rows(run, "lives-0-of-2.jsonl", rows[:5])
    write_rows(run, "lives-1-of-2.jsonl", rows[5:])
    p = subprocess.run(["/usr/bin/python3", os.path.join(REPO, "launch", "report.py"), run],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    text = open(os.path.join(run, "report", "summary.md")).read()
    assert "| push | 4 | 3 | 0.75 [0.30, 0.95] |" in text  # the screen
    assert "run so far: 2 of 3" in text
    assert "| off | push | mt-sac-frozen | 2 | 0.00 |" in text  # not 4 (the screen's rows)
    assert "| off | push | mt-qwale | 2 | 1.00 |" in text
    # paired: one win, both solve the other with ratio 300/900
    assert "| off | push | mt-qwale | 2 | 1.00 · 0.50 | 1 · 0 | 1 | 1 | 0.33 |" in text
    assert os.path.exists(os.path.join(run, "report", "survival.png"))


def test_discriminator_only_lives_are_their_own_method_in_the_report(tmp_path):
    run = str(tmp_path)
    write_rows(run, "lives.jsonl", [dict(row("mt-qwale", 1, True, 100), reward="disc+env"),
                                    dict(row("mt-qwale", 1, False, 900), reward="disc"),
                                    dict(row("mt-sac-finetune", 1, True, 300), reward="env")])
    p = subprocess.run(["/usr/bin/python3", os.path.join(REPO, "launch", "report.py"), run],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    text = open(os.path.join(run, "report", "summary.md")).read()
    assert "| push | mt-qwale | off | 1 | 1.00 |" in text
    assert "| push | mt-qwale-disc-only | off | 1 | 0.00 |" in text
    # each paired with fine-tune on its own
    assert "| off | push | mt-qwale-disc-only | 1 | 0.00 · 1.00 | 0 · 1 |" in text
