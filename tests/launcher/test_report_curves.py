"""The report's pretraining curves (mtqlib/report): every task's series has the
points the actors' evaluation episodes give it, from the held evaluations too."""
import json
import os

from mtqlib.report import figures
from mtqlib.report import rows as report_rows


def write_metrics(run, rows):
    os.makedirs(os.path.join(run, "metrics"), exist_ok=True)
    with open(os.path.join(run, "metrics", "actor-0.jsonl"), "w") as f:
        for r in rows:
            f.write(json.dumps(r) + "\n")
    with open(os.path.join(run, "config.pbtxt"), "w") as f:
        f.write("learner { publish_every_updates: 100 }\n")


def test_every_task_gets_a_point_per_evaluation_episode(tmp_path):
    run = str(tmp_path)
    rows = []
    for v in range(1, 21):  # the warm start: inserts held, only held evaluations
        for task in ("push", "drawer-open"):
            rows.append({"t": v, "task": task, "eval": True, "held": True, "expert": False,
                         "success": v > 10, "return": float(v), "policy_version": v})
    rows.append({"t": 30, "task": "push", "eval": False, "expert": True, "success": True,
                 "return": 999.0, "policy_version": 20})  # an expert's: not the policy's
    write_metrics(run, rows)
    series = report_rows.pretraining_series(run)
    assert set(series) == {"push", "drawer-open"}
    for task, s in series.items():
        xs, ys = s["success"]
        assert len(xs) == 20, task
        assert xs[0] == 100 and xs[-1] == 2000  # policy version x publish interval
        assert ys[0] == 0 and ys[-1] == 1
        assert max(s["return"][1]) < 999
    assert figures.pretraining_curves_figure(run, str(tmp_path / "p.png"))
    assert os.path.getsize(tmp_path / "p.png") > 0


def test_without_evaluations_the_training_episodes_are_the_points(tmp_path):
    run = str(tmp_path)
    write_metrics(run, [{"t": i, "task": "push", "eval": False, "expert": False,
                         "success": False, "return": 1.0, "policy_version": i}
                        for i in range(7)])
    assert len(report_rows.pretraining_series(run)["push"]["success"][0]) == 7
    write_metrics(run, [])
    assert report_rows.pretraining_series(run) == {}
    assert not figures.pretraining_curves_figure(run, str(tmp_path / "p.png"))
