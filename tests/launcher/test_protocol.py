"""The single-life protocol (mtqlib/protocol.py): the shipped file, what a bad
file is told, the lives of a stratum's waves, the second stage planned from
the first's rows, and rows collected into the committed folder."""
import json
import os

import pytest

from conftest import REPO
from mtqlib import protocol
from mtqlib.errors import LaunchError

HEADER = {"hard_lives": 1, "prior": "abcd1234", "novelty": "layout", "max_steps": 100000}


def write_protocol(tmp_path, strata=None, legs=None, extra=""):
    hard = tmp_path / "prior" / "hard_lives.jsonl"
    hard.parent.mkdir(exist_ok=True)
    lives = [{"task": t, "seed": s, "masking": "off"}
             for s in (1, 2, 3) for t in ("push", "drawer-open")]
    hard.write_text("\n".join(json.dumps(x) for x in [HEADER] + lives) + "\n")
    strata = strata or """
  - id: A
    title: test
    prior: %s
    config: deploy/configs/hard_lives.pbtxt
    masking: "off"
    methods: [mt-qwale, mt-sac-frozen]
    waves:
      - per_task: 1
      - tasks: [push]
""" % (tmp_path / "prior")
    text = """protocol: test
rows: %s
runs: %s
jobs: 1
frozen_salt: 1
statistics: {compare: [mt-qwale, mt-sac-finetune], bootstrap_seed: 0, bootstrap_reps: 10000}
legs: %s
%sstrata:%s""" % (tmp_path / "rows", tmp_path / "runs", legs or "[A@30000, A@100000]", extra,
                  strata)
    path = tmp_path / "p.yaml"
    path.write_text(text)
    return str(path)


def row(task, seed, method, success, budget, prior="abcd1234", **more):
    r = {"task": task, "seed": seed, "method": method, "masking": "off", "success": success,
         "steps": 100 if success else budget, "max_steps": budget, "prior": prior,
         "novelty": "layout", "reward": "disc+env", "wall_s": 1.0}
    if method == "mt-sac-frozen":
        r["action_salt"] = 1
    r.update(more)
    return r


def test_the_shipped_protocol_loads_and_plans_stratum_a():
    p = protocol.load()
    assert p.legs[0] == ("A", 30000) and p.legs[1] == ("A", 100000)
    assert [s for s, _ in p.legs][:4] == ["A", "A", "B", "B"]
    pairs = protocol.plan(p, "A", 30000)
    lives = {(l["task"], l["seed"]) for l, _ in pairs}
    assert len(pairs) == 3 * len(lives)
    # 20 a task where the screen has them (window-close has 9, window-open 15)
    per_task = {}
    for task, _ in lives:
        per_task[task] = per_task.get(task, 0) + 1
    assert per_task["window-close"] == 9 and per_task["pick-place"] == 20
    # The first 10 a task come first.
    first = [l for l, m in pairs if m == "mt-qwale"][:60]
    assert all(l["wave"] == 0 for l in first)


def test_waves_take_the_first_lives_of_each_task_in_file_order(tmp_path):
    p = protocol.load(write_protocol(tmp_path))
    lives = [(l["task"], l["seed"], l["wave"]) for l, m in protocol.plan(p, "A", 30000)
             if m == "mt-qwale"]
    assert lives == [("push", 1, 0), ("drawer-open", 1, 0), ("push", 2, 1), ("push", 3, 1)]


@pytest.mark.parametrize("strata,legs,message", [
    pytest.param(None, "[A@30000, B@100000]", "legs[1]: 'B@100000' is not STRATUM@BUDGET",
                 id="leg-of-no-stratum"),
    pytest.param(None, "[A@100000, A@30000]",
                 "legs: stratum A: at most two budgets, the shorter first", id="legs-out-of-order"),
    pytest.param("""
  - id: A
    prior: x
    config: c
    masking: "off"
    methods: [mt-qwale, mt-qwail]
    waves: [{per_task: 1}]
""", None, ":13: strata[0].methods[1]: unknown method 'mt-qwail'", id="unknown-method"),
    pytest.param("""
  - id: A
    prior: x
    config: c
    masking: "off"
    methods: [mt-qwale]
    waves: [{per_task: 0}]
""", None, "strata[0].waves[0].per_task: a positive integer", id="per-task-zero"),
    pytest.param("""
  - id: A
    prior: x
    masking: "off"
    methods: [mt-qwale]
    waves: [{per_task: 1}]
""", None, "strata[0].config: missing", id="config-missing"),
])
def test_a_bad_protocol_names_file_line_and_field(tmp_path, strata, legs, message):
    path = write_protocol(tmp_path, strata=strata, legs=legs)
    with pytest.raises(LaunchError) as e:
        protocol.load(path)
    assert path in str(e.value) and message in str(e.value), str(e.value)
    # The control: the same file with the default strata and legs loads.
    protocol.load(write_protocol(tmp_path))


def commit(p, sid, budget, rows):
    path = p.rows_file(sid, budget)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "a") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")


def test_the_second_stage_reruns_what_each_method_left_unsolved(tmp_path):
    p = protocol.load(write_protocol(tmp_path))
    assert protocol.plan(p, "A", 100000) is None  # nothing of the first stage yet
    lives = [("push", 1), ("drawer-open", 1), ("push", 2), ("push", 3)]
    rows = [row(t, s, "mt-qwale", s != 2, 30000) for t, s in lives]
    commit(p, "A", 30000, rows)
    assert protocol.plan(p, "A", 100000) is None  # frozen's rows are missing
    commit(p, "A", 30000, [row(t, s, "mt-sac-frozen", False, 30000) for t, s in lives])
    second = [(l["task"], l["seed"], m) for l, m in protocol.plan(p, "A", 100000)]
    assert second == [("push", 1, "mt-sac-frozen"), ("drawer-open", 1, "mt-sac-frozen"),
                      ("push", 2, "mt-qwale"), ("push", 2, "mt-sac-frozen"),
                      ("push", 3, "mt-sac-frozen")]
    assert protocol.next_leg(p)[:2] == ("A", 100000)


def test_frozen_rows_key_on_the_salt_and_qwale_rows_on_the_reward(tmp_path):
    p = protocol.load(write_protocol(tmp_path))
    life = {"task": "push", "seed": 1, "masking": "off"}
    s = p.strata["A"]
    assert protocol.row_key(life, "mt-sac-frozen", p, s) == "push|mt-sac-frozen|off|1|salt1"
    assert protocol.row_key(life, "mt-qwale", p, s) == "push|mt-qwale|off|1"
    s = dict(s, disc_only=True)
    assert protocol.row_key(life, "mt-qwale", p, s) == "push|mt-qwale|off|1|disc"
    assert protocol.row_key(life, "mt-sac-frozen", p, s) == "push|mt-sac-frozen|off|1|salt1"


def test_collect_adds_each_life_once_and_refuses_another_budget(tmp_path):
    p = protocol.load(write_protocol(tmp_path))
    results = os.path.join(p.run_dir("A", 30000), "results")
    os.makedirs(results)
    good = [row("push", 1, "mt-qwale", True, 30000), row("push", 1, "mt-sac-frozen", False, 30000)]
    with open(os.path.join(results, "lives-0-of-2.jsonl"), "w") as f:
        f.write("\n".join(json.dumps(r) for r in good) + "\n")
    assert protocol.collect(p, "A", 30000) == 2
    assert protocol.collect(p, "A", 30000) == 0
    assert len(protocol.committed(p, "A", 30000)) == 2
    with open(os.path.join(results, "lives-1-of-2.jsonl"), "w") as f:
        f.write(json.dumps(row("push", 2, "mt-qwale", True, 100000)) + "\n")
    with pytest.raises(LaunchError, match="budget 100000"):
        protocol.collect(p, "A", 30000)
    with open(os.path.join(results, "lives-1-of-2.jsonl"), "w") as f:
        f.write(json.dumps(row("push", 2, "mt-qwale", True, 30000, prior="ffff0000")) + "\n")
    with pytest.raises(LaunchError, match="prior ffff0000"):
        protocol.collect(p, "A", 30000)
    # The run folder is seeded with the committed rows, so its runner skips them.
    protocol.seed_run_folder(p, "A", 30000)
    seeded = os.path.join(results, "lives-committed.jsonl")
    assert sum(1 for _ in open(seeded)) == 2


def test_status_counts_planned_committed_and_remaining(tmp_path):
    p = protocol.load(write_protocol(tmp_path))
    commit(p, "A", 30000, [row("push", 1, "mt-qwale", True, 30000)])
    first, second = protocol.status(p)
    assert (first["planned"], first["committed"], first["remaining"]) == (8, 1, 7)
    assert second["planned"] is None


def test_the_runners_command_line_says_budget_salt_and_reward(tmp_path):
    p = protocol.load(write_protocol(tmp_path))
    s = p.strata["A"]
    argv = protocol.base_argv(p, s, "RUN", 30000)
    at = {a: argv[i + 1] for i, a in enumerate(argv[:-1]) if a.startswith("--")}
    assert (at["--max-steps"], at["--frozen-salt"], at["--masking"]) == ("30000", "1", "off")
    assert at["--prior-dir"] == s["prior"] and "--disc-only" not in argv
    assert "--disc-only" in protocol.base_argv(p, dict(s, disc_only=True), "RUN", 30000)


def test_the_report_is_made_from_the_committed_rows(tmp_path):
    from mtqlib import protocol_report
    p = protocol.load(write_protocol(tmp_path).replace("p.yaml", "p.yaml"))
    p.strata["A"]["methods"] = ["mt-qwale", "mt-sac-finetune", "mt-sac-frozen"]
    lives = [("push", 1), ("drawer-open", 1), ("push", 2), ("push", 3)]
    first = []
    for t, s in lives:
        first += [row(t, s, "mt-qwale", s != 2, 30000, steps=1000 * s),
                  row(t, s, "mt-sac-finetune", s == 1, 30000, steps=2000),
                  row(t, s, "mt-sac-frozen", False, 30000)]
    for r in first:
        if not r["success"]:
            r["steps"] = 30000
    commit(p, "A", 30000, first)
    # The second stage: the reruns of what the first left unsolved.
    second = [row(t, s, m, m == "mt-qwale", 100000, steps=50000)
              for l, m in protocol.plan(p, "A", 100000) for t, s in [(l["task"], l["seed"])]]
    for r in second:
        if not r["success"]:
            r["steps"] = 100000
    commit(p, "A", 100000, second)
    rows = protocol_report.effective_rows(p, "A", 100000)
    qwale = sorted((r["task"], r["seed"], r["steps"], r.get("stage")) for r in rows
                   if r["method"] == "mt-qwale")
    assert qwale == [("drawer-open", 1, 1000, 30000), ("push", 1, 1000, 30000),
                     ("push", 2, 50000, None), ("push", 3, 3000, 30000)]
    assert all(r["max_steps"] == 100000 for r in rows)
    assert protocol_report.write_report(p) == 0
    text = open(os.path.join(p.rows_dir, "report.md")).read()
    assert "| A@30000 | MT-QWALE / fine-tune | 4 | 3/4 = 0.75" in text
    assert "| A@100000 | MT-QWALE / fine-tune | 4 | 4/4 = 1.00" in text
    assert "| push | 3 |" in text
    for budget in (30000, 100000):
        assert os.path.getsize(os.path.join(p.rows_dir, "survival-A-%d.png" % budget)) > 10000
    assert set(json.load(open(os.path.join(p.rows_dir, "report.json")))) == {"A@30000", "A@100000"}


def test_a_wave_takes_its_first_lives_and_an_ablation_reads_another_strata_rows(tmp_path):
    from mtqlib import protocol_report
    strata = """
  - id: A
    prior: %s
    config: deploy/configs/hard_lives.pbtxt
    masking: "off"
    methods: [mt-qwale]
    waves: [{tasks: [push]}]
  - id: D
    prior: %s
    config: deploy/configs/hard_lives.pbtxt
    masking: "off"
    methods: [mt-qwale-uniform-weights]
    compare: [mt-qwale, mt-qwale-uniform-weights]
    rows_from: A
    waves: [{tasks: [push], first: 2}]
""" % (tmp_path / "prior", tmp_path / "prior")
    p = protocol.load(write_protocol(tmp_path, strata=strata, legs="[A@30000, D@30000]"))
    assert [(l["seed"], m) for l, m in protocol.plan(p, "D", 30000)] == [
        (1, "mt-qwale-uniform-weights"), (2, "mt-qwale-uniform-weights")]
    commit(p, "A", 30000, [row("push", s, "mt-qwale", True, 30000) for s in (1, 2, 3)])
    commit(p, "D", 30000, [row("push", s, "mt-qwale-uniform-weights", s == 1, 30000)
                           for s in (1, 2)])
    rows = protocol_report.effective_rows(p, "D", 30000)
    assert sorted((r["seed"], r["method"]) for r in rows) == [
        (1, "mt-qwale"), (1, "mt-qwale-uniform-weights"), (2, "mt-qwale"),
        (2, "mt-qwale-uniform-weights")]  # A's third life is not D's
    _, stats = protocol_report.leg_statistics(p, "D", 30000)
    assert (stats["a"], stats["b"], stats["lives"]) == ("mt-qwale", "mt-qwale-uniform-weights", 2)


def test_a_bf16_stratum_runs_bf16_and_pairs_its_rows_with_the_fp32_rows_it_reads(tmp_path):
    from mtqlib import protocol_report
    strata = """
  - id: A
    prior: %s
    config: deploy/configs/hard_lives.pbtxt
    masking: "off"
    methods: [mt-qwale]
    waves: [{tasks: [push]}]
  - id: E
    prior: %s
    config: deploy/configs/hard_lives.pbtxt
    masking: "off"
    precision: bf16
    methods: [mt-qwale]
    compare: [mt-qwale@bf16, mt-qwale]
    rows_from: A
    waves: [{tasks: [push], first: 2}]
""" % (tmp_path / "prior", tmp_path / "prior")
    p = protocol.load(write_protocol(tmp_path, strata=strata, legs="[E@30000]",
                                     extra="report: report-e\ntitle: bf16 check\n"))
    argv = protocol.base_argv(p, p.strata["E"], "RUN", 30000)
    assert argv[argv.index("--precision") + 1] == "bf16"
    assert "--precision" not in protocol.base_argv(p, p.strata["A"], "RUN", 30000)
    commit(p, "A", 30000, [row("push", s, "mt-qwale", True, 30000, steps=100 * s,
                               precision="fp32") for s in (1, 2, 3)])
    commit(p, "E", 30000, [row("push", s, "mt-qwale", s == 1, 30000, precision="bf16")
                           for s in (1, 2)])
    rows = protocol_report.effective_rows(p, "E", 30000)
    assert sorted((r["seed"], r["method"]) for r in rows) == [
        (1, "mt-qwale"), (1, "mt-qwale@bf16"), (2, "mt-qwale"), (2, "mt-qwale@bf16")]
    _, stats = protocol_report.leg_statistics(p, "E", 30000)
    assert (stats["a"], stats["b"], stats["lives"]) == ("mt-qwale@bf16", "mt-qwale", 2)
    assert stats["overall"]["success"]["difference"]["estimate"] == -0.5
    # The control: without the relabelling, a bf16 row never pairs with an fp32 one.
    from mtqlib import lifestats
    raw = [row("push", 1, "x", True, 30000, precision="bf16"),
           row("push", 1, "y", True, 30000, precision="fp32")]
    assert lifestats.paired(raw, "x", "y") == []
    assert protocol_report.write_report(p) == 0
    text = open(os.path.join(p.rows_dir, "report-e.md")).read()
    assert text.startswith("# bf16 check: where it stands")
    assert "| E@30000 | MT-QWALE (bf16) / MT-QWALE | 2 |" in text


@pytest.mark.parametrize("field, value, message", [
    ("precision", "fp16", "strata[0].precision: one of fp32, bf16"),
    ("compare", "[mt-qwale@bf16, mt-qwale]", "strata[0].compare: two methods"),
])
def test_a_bad_precision_or_arm_is_named(tmp_path, field, value, message):
    strata = """
  - id: A
    prior: x
    config: deploy/configs/hard_lives.pbtxt
    masking: "off"
    methods: [mt-qwale]
    %s: %s
    waves: [{per_task: 1}]
""" % (field, value)
    path = write_protocol(tmp_path, strata=strata, legs="[A@30000]")
    with pytest.raises(LaunchError) as e:
        protocol.load(path)
    assert message in str(e.value), str(e.value)
    # The control: bf16 rows of the stratum's own precision are a valid arm.
    protocol.load(write_protocol(tmp_path, strata=strata.replace(
        "%s: %s" % (field, value), "precision: bf16\n    compare: [mt-qwale@bf16, mt-qwale]"),
        legs="[A@30000]"))


def test_the_bf16_protocol_runs_a_prefix_of_the_single_life_protocols_stratum_b():
    main = protocol.load()
    eq = protocol.load(os.path.join(REPO, "deploy", "protocols", "bf16-equivalence.yaml"))
    for field in ("title", "prior", "config", "masking"):
        assert eq.strata["B"][field] == main.strata["B"][field], field
    assert eq.rows_dir == main.rows_dir and eq.runs_dir == main.runs_dir
    assert eq.doc["frozen_salt"] == main.doc["frozen_salt"]
    assert [s for s, _ in eq.legs] == ["B", "EQ", "EF"]
    # Its B rows are rows main's B@30000 plans: the same keys, so done there.
    mine = [(l, m) for l, m in protocol.plan(eq, "B", 30000)]
    planned = {protocol.row_key(l, m, main, main.strata["B"])
               for l, m in protocol.plan(main, "B", 30000)}
    assert len(mine) == 80
    assert {protocol.row_key(l, m, eq, eq.strata["B"]) for l, m in mine} <= planned
    first40 = [l for l, _ in protocol.plan(main, "D", 30000)]
    assert [l for l, m in mine if m == "mt-qwale"] == first40
    for sid in ("EQ", "EF"):
        assert eq.strata[sid]["precision"] == "bf16" and eq.strata[sid]["rows_from"] == "B"
        assert [l for l, _ in protocol.plan(eq, sid, 30000)] == first40
