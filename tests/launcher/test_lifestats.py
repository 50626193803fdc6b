"""The single-life statistics (mtqlib/lifestats.py) against values worked out
by hand or printed in textbooks, the merge of rows from several runs, and
lives on every core through the real mtq-single-life."""
import glob
import json
import math
import os
import random
import statistics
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
    # Exact up to 50 nonzero differences; the normal approximation (method
    # "normal", and the default above 50) is close to the exact tail there.
    d = [x if x % 4 else -x for x in range(1, 26)]
    exact = lifestats.wilcoxon(d)[1]
    approx = lifestats.wilcoxon(d, method="normal")[1]
    assert 0.01 < exact < 0.2 and abs(approx - exact) < 0.05
    assert lifestats.signed_rank(d + [26])["method"] == "exact"
    assert lifestats.signed_rank(list(range(1, 52)))["method"] == "normal"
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
    assert c["lives"] == 4 and c["unpaired"] == 1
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


# Pairing and the protocol's statistics (against SciPy: test_lifestats_scipy.py).

def life(method, seed, success, steps, task="push", **kw):
    """A row as mtq-single-life writes it, with its setup."""
    r = dict(row(method, seed, success, steps if success else 1000, task), max_steps=1000,
             prior="c0ffee00", novelty="layout")
    return dict(r, **kw)


def test_paired_matches_the_same_life_under_the_same_setup():
    rows = [life("a", 1, True, 10), life("b", 1, True, 20),
            life("a", 2, True, 10, masking="on"), life("b", 2, True, 20),
            life("a", 3, True, 10, prior="0badc0de"), life("b", 3, True, 20),
            life("a", 4, True, 10, max_steps=500), life("b", 4, True, 20),
            life("a", 5, True, 10, novelty="wind"), life("b", 5, True, 20),
            life("a", 6, True, 10, task="drawer-open"), life("b", 6, True, 20, task="drawer-open"),
            life("a", 7, True, 10), life("b", 7, True, 20, action_salt=3),  # salted: same life
            life("a", 8, True, 10, precision="bf16"), life("b", 8, True, 20),
            life("a", 9, True, 10, precision="fp32"), life("b", 9, True, 20),  # none is fp32
            life("a", 10, True, 10, precision="bf16"), life("b", 10, True, 20, precision="bf16"),
            life("c", 1, True, 5)]
    del rows[0]["novelty"]  # no novelty: the seed's, "layout"
    pairs = lifestats.paired(rows, "a", "b")
    assert [(x["task"], x["seed"], y["seed"]) for x, y in pairs] == \
        [("drawer-open", 6, 6), ("push", 1, 1), ("push", 7, 7), ("push", 9, 9), ("push", 10, 10)]
    match = lifestats.pairing(rows, "a", "b")
    assert (match["unpaired"], match["duplicates"]) == (10, 0)
    with pytest.raises(ValueError, match="against itself"):
        lifestats.pairing(rows, "a", "a")


def test_a_salted_rerun_stands_for_its_life():
    # The frozen prior's screen row of a hard life failed by construction; a
    # salted rerun of it is the fresh draw that pairs with the learner.
    rows = [life("mt-sac-frozen", 1, False, 1000, action_salt=0), life("mt-qwale", 1, True, 300),
            life("mt-sac-frozen", 1, True, 200, action_salt=7),
            life("mt-sac-frozen", 1, True, 90, salt=8)]
    match = lifestats.pairing(rows, "mt-qwale", "mt-sac-frozen")
    assert [(x["steps"], y["steps"]) for x, y in match["pairs"]] == [(300, 200)]
    assert (match["unpaired"], match["duplicates"]) == (0, 2)


PROTOCOL = [  # (task, seed, steps of q, steps of f), None: failed within 1000
    ("push", 1, 100, 200), ("push", 2, None, 300), ("push", 3, 250, None), ("push", 4, 50, 400),
    ("push", 5, 900, 600), ("push", 6, None, None), ("push", 7, 120, 100),
    ("drawer-open", 1, 10, 40), ("drawer-open", 2, 30, 20), ("drawer-open", 3, None, None),
    ("drawer-open", 4, 70, 70)]


def protocol_rows():
    rows = []
    for task, seed, q, f in PROTOCOL:
        rows += [life("q", seed, q is not None, q, task), life("f", seed, f is not None, f, task)]
    return rows + [life("q", 9, True, 5), life("f", 9, True, 5, prior="0badc0de")]


def test_protocol_statistics_keys_and_json():
    out = lifestats.protocol_statistics(protocol_rows(), "q", "f")
    assert set(out) == {"a", "b", "lives", "unpaired", "duplicates", "budget", "level",
                        "bootstrap", "wilcoxon", "overall", "task_balanced", "per_task"}
    assert (out["a"], out["b"], out["lives"], out["unpaired"], out["budget"]) == \
        ("q", "f", 11, 2, 1000)
    assert out["level"] == 0.95 and out["bootstrap"] == {"reps": 10_000, "seed": 0,
                                                         "interval": "percentile"}
    assert set(out["overall"]) == {"weighting", "lives", "success", "steps_both_solved",
                                   "survival", "rmst", "probability_of_improvement"}
    assert out["overall"]["weighting"].startswith("hard-set weighted")
    assert out["task_balanced"]["weighting"].startswith("task-balanced")
    assert list(out["per_task"]) == ["drawer-open", "push"]
    assert json.loads(json.dumps(out, allow_nan=False)) == json.loads(json.dumps(out))
    assert lifestats.protocol_statistics(protocol_rows(), "q", "f") == out  # deterministic


def test_protocol_success_and_its_paired_difference():
    s = lifestats.protocol_statistics(protocol_rows(), "q", "f")["overall"]["success"]
    assert (s["a"]["k"], s["b"]["k"], s["a"]["n"]) == (8, 8, 11)
    assert s["a"]["interval"] == list(lifestats.wilson(8, 11))
    assert (s["a_only"], s["b_only"], s["p_mcnemar"]) == (1, 1, 1.0)
    assert s["difference"]["estimate"] == 0.0
    assert s["difference"]["interval"] == list(lifestats.newcombe(7, 1, 1, 2))


def test_protocol_steps_test_the_log_ratios():
    st = lifestats.protocol_statistics(protocol_rows(), "q", "f")["overall"]["steps_both_solved"]
    # In life order: drawer-open's lives, then push's.
    both = [(10, 40), (30, 20), (70, 70), (100, 200), (50, 400), (900, 600), (120, 100)]
    logs = [math.log(x / y) for x, y in both]
    assert st["lives"] == 7
    assert st["median_log_ratio"] == pytest.approx(statistics.median(logs))
    assert st["ratio"] == pytest.approx(math.exp(statistics.median(logs)))
    # The zero (70 against 70) dropped; ranks 1, 2.5, 2.5 (1.5 twice), 4, 5, 6 and
    # W+ = 6: 13 of the 64 sign patterns as extreme on each side. The step
    # differences rank otherwise (W+ = 8, p = 0.6875).
    w = st["wilcoxon"]
    assert (w["n"], w["zeros_dropped"], w["w_plus"], w["method"]) == (6, 1, 6.0, "exact")
    assert w["p"] == pytest.approx(26 / 64)
    assert lifestats.signed_rank([x - y for x, y in both])["p"] == pytest.approx(0.6875)
    # The interval: 10,000 resamples of the log ratios at seed 0, percentiles.
    rng = random.Random(0)
    meds = sorted(statistics.median(rng.choices(logs, k=7)) for _ in range(10_000))
    lo, hi = lifestats.percentile_interval(meds, 0.95)
    assert st["log_ratio_interval"] == pytest.approx([lo, hi])
    assert st["ratio_interval"] == pytest.approx([math.exp(lo), math.exp(hi)])


def test_comparison_tests_the_log_ratios():
    rows = [life("q", s, True, q) for s, q in enumerate([100, 50, 900, 120, 10, 30])] + \
        [life("f", s, True, f) for s, f in enumerate([200, 400, 600, 100, 40, 20])]
    assert lifestats.comparison(rows, "q", "f")["p_wilcoxon"] == pytest.approx(26 / 64)


def test_protocol_censoring_aware_steps():
    out = lifestats.protocol_statistics(protocol_rows(), "q", "f")
    r = out["overall"]["rmst"]
    q = [1000 if x is None else x for _, _, x, _ in PROTOCOL]
    f = [1000 if x is None else x for _, _, _, x in PROTOCOL]
    assert r["budget"] == 1000
    assert r["a"] == pytest.approx(statistics.fmean(q))
    assert r["b"] == pytest.approx(statistics.fmean(f))
    assert r["difference"] == pytest.approx(statistics.fmean(q) - statistics.fmean(f))
    rng = random.Random(0)
    d = sorted((t, s, x - y) for (t, s, _, _), x, y in zip(PROTOCOL, q, f))  # in life order
    d = [x for _, _, x in d]
    means = sorted(statistics.fmean(rng.choices(d, k=len(d))) for _ in range(10_000))
    assert r["interval"] == pytest.approx(list(lifestats.percentile_interval(means, 0.95)))
    km = out["overall"]["survival"]["a"]
    assert km["times"] == [10, 30, 50, 70, 100, 120, 250, 900]
    assert km["survival"][-1] == pytest.approx(3 / 11)
    # An explicit budget: lives solved after it count as not solved within it.
    short = lifestats.protocol_statistics(protocol_rows(), "q", "f", budget=200)
    assert short["budget"] == 200
    assert short["overall"]["rmst"]["a"] == pytest.approx(statistics.fmean(min(x, 200) for x in q))
    with pytest.raises(ValueError, match="exceeds the max_steps 1000"):
        lifestats.protocol_statistics(protocol_rows(), "q", "f", budget=5000)


def brute_poi(pairs):
    def score(steps):
        return (0, 0) if steps is None else (1, -steps)
    wins = [1.0 if score(x) > score(y) else 0.5 if score(x) == score(y) else 0.0
            for x, _ in pairs for _, y in pairs]
    return statistics.fmean(wins)


def test_protocol_probability_of_improvement_and_pooling():
    out = lifestats.protocol_statistics(protocol_rows(), "q", "f")
    push = [(q, f) for t, _, q, f in PROTOCOL if t == "push"]
    drawer = [(q, f) for t, _, q, f in PROTOCOL if t == "drawer-open"]
    tb, per = out["task_balanced"], out["per_task"]
    assert per["push"]["probability_of_improvement"]["estimate"] == pytest.approx(brute_poi(push))
    assert tb["probability_of_improvement"]["estimate"] == \
        pytest.approx((brute_poi(push) + brute_poi(drawer)) / 2)
    assert out["overall"]["probability_of_improvement"]["estimate"] == \
        pytest.approx(brute_poi(push + drawer))
    lo, hi = tb["probability_of_improvement"]["interval"]
    assert 0 <= lo < tb["probability_of_improvement"]["estimate"] < hi <= 1
    # Task-balanced: the mean of the two tasks' rates (5/7 and 3/4 for q), not 8/11.
    assert tb["success_a"] == pytest.approx((5 / 7 + 3 / 4) / 2)
    assert out["overall"]["success"]["a"]["rate"] == pytest.approx(8 / 11)
    assert tb["rmst_difference"] == pytest.approx(
        (per["push"]["rmst"]["difference"] + per["drawer-open"]["rmst"]["difference"]) / 2)
    other = lifestats.protocol_statistics(protocol_rows(), "q", "f", seed=1)
    assert other["task_balanced"]["probability_of_improvement"]["interval"] != [lo, hi]


def test_protocol_statistics_refuses_what_it_cannot_compute():
    with pytest.raises(ValueError, match="no life that both q and x ran"):
        lifestats.protocol_statistics(protocol_rows(), "q", "x")
    rows = [row("q", 1, True, 10), row("f", 1, False, 1000)]  # no max_steps
    with pytest.raises(ValueError, match="without max_steps"):
        lifestats.protocol_statistics(rows, "q", "f")
    assert lifestats.protocol_statistics(rows, "q", "f", budget=1000)["overall"]["rmst"]["a"] == 10
    nothing_solved = [life("q", 1, False, 0), life("f", 1, False, 0)]
    st = lifestats.protocol_statistics(nothing_solved, "q", "f")["overall"]["steps_both_solved"]
    assert st == {"lives": 0, "median_log_ratio": None, "ratio": None,
                  "log_ratio_interval": None, "ratio_interval": None, "wilcoxon": None}


def test_seed_novelty_is_the_launchers():
    from mtqlib.lives import SEED_NOVELTY
    assert lifestats.SEED_NOVELTY == SEED_NOVELTY
