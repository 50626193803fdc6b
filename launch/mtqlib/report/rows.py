"""The rows a report is made of: a run's lives (RUN/results/lives*.jsonl),
its hard-life set, its actors' pretraining episodes; the orders the tables
and figures list tasks and methods in."""
import glob
import os
import re
import statistics
import sys

from .. import jsonl, lifestats
from ..lives import SEED_NOVELTY, life_key


DISC_ONLY = "-disc-only"  # a method on the discriminator's reward alone (`--disc-only`)


METHOD_ORDER = ["mt-qwale", "mt-qwale-disc-only", "mt-qwale-env-reward",
                "mt-qwale-uniform-weights", "qwale-single-task",
                "mt-sac-finetune", "mt-sac-frozen"]


METHOD_NAMES = {"mt-qwale": "MT-QWALE", "mt-sac-finetune": "MT-SAC fine-tune",
                "mt-sac-frozen": "MT-SAC frozen"}


TASK_ORDER = ["pick-place", "window-open", "window-close", "drawer-open", "drawer-close",
              "push", "button-press-topdown", "reach", "door-open", "peg-insert-side"]


def load_lives(run):
    """The rows of RUN/results/lives*.jsonl (lives.jsonl and the shards'
    lives-I-of-N.jsonl), one per life: files in name order, the first row of a
    life wins, as mtq-single-life's resume and `mtq merge-lives` keep it; lines
    cut by an interruption are skipped. Sorted by life, so no order of the
    rows can change a table."""
    lives = {}
    for path in sorted(glob.glob(os.path.join(run, "results", "lives*.jsonl"))):
        for r in jsonl.rows(path):
            if r.get("reward") == "disc":  # its own experiment: its own name in every table
                r = dict(r, method=r.get("method", "") + DISC_ONLY)
            lives.setdefault(life_key(r), r)
    return [lives[k] for k in sorted(lives)]


def hard_set(run):
    """(header, {(task, seed, masking)}) of RUN/hard_lives.jsonl (the copy
    `launch/mtq hard-lives` leaves), or None when the run has none."""
    path = os.path.join(run, "hard_lives.jsonl")
    if not os.path.exists(path):
        return None
    rows = list(jsonl.rows(path))
    if not rows or rows[0].get("hard_lives") != 1:
        sys.exit(f"{path}: no hard-life header")
    return rows[0], {lifestats.life_of(r) for r in rows[1:]}


def ordered(values, order):
    values = set(values)
    return [v for v in order if v in values] + sorted(values - set(order))


def groups(lives):
    tasks = ordered([r["task"] for r in lives], TASK_ORDER)
    methods = ordered([r["method"] for r in lives], METHOD_ORDER)
    maskings = ordered([r["masking"] for r in lives], ["off", "on"])
    return tasks, methods, maskings


def select(lives, **kw):
    return [r for r in lives if all(r[k] == v for k, v in kw.items())]


def read_jsonl(path):
    return list(jsonl.rows(path))


def publish_every_updates(run):
    """learner.publish_every_updates of the run's config (the launcher's copy), else 50."""
    try:
        with open(os.path.join(run, "config.pbtxt")) as f:
            m = re.search(r"\bpublish_every_updates\s*:\s*(\d+)", f.read())
        return int(m.group(1)) if m else 50
    except OSError:
        return 50


def pretraining_series(run, window=5):
    """Per task, the return and the success of the acting policy against the
    learner update that made it (its version x publish_every_updates), each a
    mean over the task's last `window` episodes: of the evaluation episodes
    (the actors run them also while the warm start holds their inserts back),
    else of the training episodes. {task: {"return": (xs, ys), "success": (xs, ys)}}."""
    per_task = {}
    for path in sorted(glob.glob(os.path.join(run, "metrics", "actor-*.jsonl"))):
        for r in read_jsonl(path):
            if isinstance(r.get("success"), bool) and "task" in r and not r.get("expert"):
                per_task.setdefault(r["task"], []).append(r)
    k = publish_every_updates(run)
    series = {}
    for task in ordered(per_task, TASK_ORDER):
        eps = sorted(per_task[task], key=lambda r: r.get("t", 0))
        rows = [r for r in eps if r.get("eval")] or eps
        xs = [r.get("policy_version", 0) * k for r in rows]
        series[task] = {}
        for key in ("return", "success"):
            vals = [float(r.get(key, 0)) for r in rows]
            series[task][key] = (xs, [statistics.mean(vals[max(0, i - window + 1):i + 1])
                                      for i in range(len(vals))])
    return series


def novelty_of(row):
    return row.get("novelty", SEED_NOVELTY)


def by_novelty(runs):
    """{novelty: lives} over the runs' results (a run may hold several)."""
    out = {}
    for run in runs:
        for r in load_lives(run):
            out.setdefault(novelty_of(r), []).append(r)
    return out


def rescued(lives, method):
    """(lives the frozen prior fails, how many of the same task, seed and
    masking `method` wins)."""
    won = {lifestats.life_of(r): r["success"] for r in select(lives, method=method)}
    failed = [r for r in select(lives, method="mt-sac-frozen") if not r["success"]]
    return len(failed), sum(1 for r in failed if won.get(lifestats.life_of(r)))
