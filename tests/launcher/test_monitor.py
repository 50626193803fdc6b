"""launch/mtqlib/monitor.py: rates, alerts and the rendered dashboard from
status snapshots and metrics rows (no cluster: the C++ MonitorTest drives the
dashboard in tmux against a real one)."""
import json

from mtqlib.monitor import MetricsTail, Model, drop_total, render, sparkline


def status(role, i, counters, age=0.1, state="running", pid=0):
    return {"role": role, "id": i, "state": state, "host": "", "pid": pid, "age_s": age,
            "counters": counters}


def learner(step, waits=0, state="running"):
    return status("learner", 0, {"update_step": step, "policy_version": step // 10,
                                 "updates_per_s": 0, "sample_waits": waits}, state=state)


def actor(i, steps, sent, age=0.1, dropped=None):
    return status("actor", i, {"env_steps": steps, "transitions_sent": sent, "episodes": 1,
                               "policy_version": 3, "write_waits": 0, "dropped": dropped or {}},
                  age=age)


def test_rates_are_per_second_over_the_history():
    m = Model(clock=lambda: 12.0)
    m.add_snapshot([learner(100), actor(0, 1000, 900)], t=10.0)
    m.add_snapshot([learner(300), actor(0, 1500, 1300)], t=12.0)
    assert m.rate(("learner", 0), lambda c: c["update_step"]) == 100.0
    assert m.rate(("actor", 0), lambda c: c["env_steps"]) == 250.0
    assert m.rate(("actor", 7), lambda c: c["env_steps"]) is None  # never seen
    text = "\n".join(render(m))
    assert "transitions/s sent 200.0" in text
    assert "actor:0    env steps/s 250.0" in text


def test_a_silent_process_a_rising_drop_count_and_a_starving_learner_alert():
    m = Model(clock=lambda: 1.0)
    m.add_snapshot([learner(100, waits=5), actor(0, 10, 10), actor(1, 10, 10)], t=0.0)
    m.add_snapshot([learner(100, waits=40), actor(0, 20, 20, dropped={"malformed": 3}),
                    actor(1, 10, 10, age=2.5)], t=1.0)
    alerts = m.alerts()
    assert "actor:1 silent for 2.5 s" in alerts
    assert "actor:0 dropping: +3.0/s (now 3)" in alerts
    assert any(a.startswith("learner:0 starving") for a in alerts)
    text = "\n".join(render(m))
    assert "SILENT" in text.split("actor:1")[1].split("\n")[0]
    assert "ALERTS\n" in text + "\n"


def test_nothing_to_alert_on_a_healthy_cluster():
    m = Model(clock=lambda: 1.0)
    m.add_snapshot([learner(100), actor(0, 10, 10)], t=0.0)
    m.add_snapshot([learner(200), actor(0, 20, 20)], t=1.0)
    assert m.alerts() == []
    assert "ALERTS  none" in render(m)


def test_a_restarted_process_counts_from_its_reset_not_backwards():
    m = Model(clock=lambda: 3.0)
    m.add_snapshot([learner(500, waits=50)], t=0.0)
    m.add_snapshot([learner(600, waits=60)], t=1.0)
    m.add_snapshot([learner(10, waits=0)], t=2.0)   # restarted: counters from 0
    m.add_snapshot([learner(110, waits=0)], t=3.0)
    assert m.rate(("learner", 0), lambda c: c["update_step"]) == 100.0
    assert m.alerts() == []


def test_a_silent_feed_ages_every_process_and_says_so():
    now = [10.0]
    m = Model(clock=lambda: now[0])
    m.add_snapshot([learner(1), actor(0, 1, 1)], t=10.0)
    assert m.alerts() == []
    now[0] = 13.0  # mtq-status stalled: its last line says all is well
    alerts = m.alerts()
    assert "status feed silent for 3.0 s" in alerts
    assert "actor:0 silent for 3.1 s" in alerts
    m.feed_error = "status feed (mtq-status) exited with 1; ages grow from its last line"
    assert m.alerts()[0].startswith("status feed (mtq-status) exited with 1")


def test_expert_episodes_do_not_count_as_the_policys_success():
    m = Model(clock=lambda: 0.0)
    m.add_metrics_row("actor-0.jsonl", {"task": "push", "success": True, "expert": True})
    m.add_metrics_row("actor-0.jsonl", {"task": "push", "success": False, "expert": False})
    assert list(m.episodes["push"]) == [False]


def test_drop_total_counts_every_drop_and_rejection():
    assert drop_total({"dropped": {"a": 1, "b": 2}, "store_dropped": {"c": 4},
                       "dropped_discriminator": {"d": 8},
                       "seq_accounting": {"rejected": 16}, "inserts": 99}) == 31


def test_success_per_task_and_learner_metrics_from_the_metrics_rows():
    m = Model(clock=lambda: 0.0)
    for ok in [False] * 10 + [True] * 10:
        m.add_metrics_row("actor-0.jsonl", {"task": "push", "success": ok})
    m.add_metrics_row("learner-0.jsonl", {"critic_loss": 1.5, "alpha": [0.1, 0.2]})
    m.add_snapshot([learner(5)], t=0.0)
    text = "\n".join(render(m, 200))
    assert "push                   0.50" in text
    assert "alpha per task 0.1 0.2" in text
    assert "critic loss 1.5" in text


def test_render_fits_the_width():
    m = Model(clock=lambda: 0.0)
    m.add_snapshot([learner(5), actor(0, 1, 1)], t=0.0)
    assert all(len(line) <= 40 for line in render(m, 40))


def test_sparkline():
    assert sparkline([0, 0.5, 1]) == "▁▅█"
    assert sparkline([]) == ""


def test_metrics_tail_reads_only_whole_new_lines(tmp_path):
    path = tmp_path / "learner-0.jsonl"
    path.write_text(json.dumps({"a": 1}) + "\n" + '{"a": ')
    tail = MetricsTail(str(path))
    assert tail.read() == [{"a": 1}]
    with open(path, "a") as f:
        f.write('2}\nnot json\n')
    assert tail.read() == [{"a": 2}]
    assert tail.read() == []
    assert MetricsTail(str(tmp_path / "missing.jsonl")).read() == []
