"""mtqlib.demo: what the demo prints from the actors' metrics and the statuses."""
from mtqlib.demo import episode_success, progress_line, success_so_far


def test_episode_success_keeps_the_last_five_evaluations_per_task(tmp_path):
    m = tmp_path / "metrics"
    m.mkdir()
    lines = ['{"eval": true, "task": "push", "success": %s}\n' % ("true" if i % 2 else "false")
             for i in range(7)]
    lines.insert(3, '{"eval": true, "task": "push", "succ\n')  # cut short by a kill
    lines.append('{"eval": false, "task": "reach", "success": true}\n')  # training episode
    (m / "actor-0.jsonl").write_text("".join(lines))
    (m / "actor-1.jsonl").write_text('{"eval": true, "task": "reach", "success": true}\n')
    (m / "learner-0.jsonl").write_text('{"eval": true, "task": "x", "success": true}\n')
    assert episode_success(str(tmp_path)) == {"push": [False, True, False, True, False],
                                             "reach": [True]}


def test_progress_line():
    snap = [{"role": "learner", "id": 0, "counters": {"update_step": 1200, "policy_version": 12,
                                                      "updates_per_s": 88.4}},
            {"role": "replay", "id": 0, "counters": {"online_size": 5000}},
            {"role": "actor", "id": 0, "counters": {"env_steps": 300}},
            {"role": "actor", "id": 1, "counters": {"env_steps": 200}}]
    assert progress_line(snap) == ("updates   1200  policy v12    replay    5000  "
                                   "env steps     500  updates/s    88")
    assert progress_line([]) == ("updates      0  policy v0     replay       0  "
                                 "env steps       0  updates/s     0")


def test_success_so_far():
    assert success_so_far({}) == "success so far: (no evaluation episode yet)"
    assert success_so_far({"push": [True, False], "reach": [True]}) == (
        "success so far: push 1/2  reach 1/1")


def test_life_outcomes_say_what_each_method_did_on_the_life(tmp_path):
    import json
    from mtqlib.demo import life_outcomes
    life = {"task": "drawer-open", "seed": 100004, "masking": "off"}
    results = tmp_path / "results"
    results.mkdir()
    rows = [dict(life, method="mt-sac-frozen", success=False, steps=3000),
            dict(life, method="mt-sac-finetune", success=True, steps=1069),
            dict(life, seed=100005, method="mt-qwale", success=True, steps=7),  # another life
            dict(life, method="mt-qwale", success=True, steps=1220)]
    (results / "lives.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    assert life_outcomes(str(tmp_path), life, 3000) == [
        "frozen:    no success in 3,000 steps",
        "fine-tune: success after 1,069 steps",
        "MT-QWALE:  success after 1,220 steps"]
    # A method without a row says so, not "no success".
    (results / "lives.jsonl").write_text(json.dumps(rows[0]) + "\n")
    lines = life_outcomes(str(tmp_path), life, 3000)
    assert lines[0] == "frozen:    no success in 3,000 steps"
    assert lines[1].startswith("fine-tune: no row") and lines[2].startswith("MT-QWALE:  no row")
