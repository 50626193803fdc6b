"""The report's figures (matplotlib, PNG), each written whole or not at all,
and the line under each on the page that says what to read from it."""
import glob
import os
import statistics

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .. import lifestats  # noqa: E402
from .rows import groups, pretraining_series, read_jsonl, select  # noqa: E402


COLORS = {"mt-qwale": "tab:blue", "mt-qwale-disc-only": "tab:green", "mt-qwale-env-reward": "tab:cyan", "mt-qwale-uniform-weights": "tab:olive", "qwale-single-task": "tab:purple",
          "mt-sac-finetune": "tab:orange", "mt-sac-frozen": "tab:gray"}


def grouped_axes(lives):
    """Tasks along x, one bar (or box) slot per method x masking."""
    tasks, methods, maskings = groups(lives)
    combos = [(m, k) for k in maskings for m in methods]
    fig, ax = plt.subplots(figsize=(max(6, 1.6 * len(tasks)), 4))
    return tasks, combos, fig, ax, 0.8 / max(1, len(combos))


def success_rate_figure(lives, out):
    tasks, combos, fig, ax, width = grouped_axes(lives)
    for j, (m, k) in enumerate(combos):
        xs, ys = [], []
        for i, t in enumerate(tasks):
            rows = select(lives, task=t, method=m, masking=k)
            if rows:
                xs.append(i + (j - (len(combos) - 1) / 2) * width)
                ys.append(sum(r["success"] for r in rows) / len(rows))
        bars = ax.bar(xs, ys, width, color=COLORS.get(m), alpha=1.0 if k == "off" else 0.5,
                      hatch=None if k == "off" else "//", label=f"{m} (mask {k})")
        if len(combos) * len(tasks) <= 48:  # a rate of 0 shows as 0.00, not as no bar
            ax.bar_label(bars, fmt="%.2f", fontsize=6, padding=1)
    save_rate_bars(fig, ax, tasks, "success rate", "Single life under novelty: success rate", out)


def save_rate_bars(fig, ax, labels, ylabel, title, out):
    """A bar chart of rates in [0, 1] over labels, finished and written."""
    ax.set_xticks(range(len(labels)))
    ax.set_xticklabels(labels, rotation=20)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    # Below the axes: inside, it covers the bars of whichever task sits under it.
    handles, names = ax.get_legend_handles_labels()
    ax.legend(handles, names, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.22),
              ncol=min(4, max(1, len(names))), frameon=False)
    fig.tight_layout()
    save_figure(fig, out, dpi=110)


def save_figure(fig, out, **kw):
    """fig into out, whole or not at all: a page that reloads while the report
    is remade (--follow) shows the previous figure, never half of one."""
    tmp = out + ".tmp"
    try:
        fig.savefig(tmp, format="png", **kw)
        os.replace(tmp, out)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.remove(tmp)


def steps_figure(lives, out):
    tasks, combos, fig, ax, width = grouped_axes(lives)
    for j, (m, k) in enumerate(combos):
        first = True
        for i, t in enumerate(tasks):
            steps = [r["steps_to_success"] for r in select(lives, task=t, method=m, masking=k)
                     if r["success"]]
            if not steps:
                continue
            x = i + (j - (len(combos) - 1) / 2) * width
            q = statistics.quantiles(steps, n=4) if len(steps) > 1 else [steps[0]] * 3
            ax.scatter([x] * len(steps), steps, s=8, color=COLORS.get(m), alpha=0.4)
            ax.errorbar([x], [statistics.median(steps)],
                        yerr=[[statistics.median(steps) - q[0]], [q[2] - statistics.median(steps)]],
                        fmt="o" if k == "off" else "s", color=COLORS.get(m), capsize=3,
                        label=f"{m} (mask {k})" if first else None)
            first = False
    ax.set_xticks(range(len(tasks)))
    ax.set_xticklabels(tasks, rotation=20)
    ax.set_yscale("log")
    ax.set_ylabel("steps to success (median, IQR; successes only)")
    ax.set_title("Single life under novelty: steps to success")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    else:  # nothing to draw: say so, not empty axes
        ax.text(0.5, 0.5, "no life succeeded within its step limit", ha="center", va="center",
                transform=ax.transAxes)
    fig.tight_layout()
    save_figure(fig, out, dpi=110)


def trajectory_figure(lives, masking, out):
    """End-effector paths of the lives, one row per task, one pair of panels
    (top view x-y, side view x-z) per method, so the methods never hide each
    other; each life's start (o), end (square), the object (x) and the goal
    (*) marked."""
    tasks, methods_all, _ = groups(lives)
    methods = [m for m in ("mt-qwale", "mt-sac-finetune") if m in methods_all]
    if not methods:
        return False
    fig, axes = plt.subplots(len(tasks), 2 * len(methods),
                             figsize=(3.3 * 2 * len(methods), 3.0 * len(tasks) + 0.6),
                             squeeze=False, constrained_layout=True)
    for i, t in enumerate(tasks):
        for j, m in enumerate(methods):
            top, side = axes[i][2 * j], axes[i][2 * j + 1]
            rows = sorted(select(lives, task=t, method=m, masking=masking), key=lambda r: r["seed"])
            for r in rows:
                p = r.get("trajectory") or []
                if not p:
                    continue
                xs, ys, zs = [a[0] for a in p], [a[1] for a in p], [a[2] for a in p]
                ls = "-" if r["success"] else ":"
                for ax, vs in ((top, ys), (side, zs)):
                    ax.plot(xs, vs, ls, color=COLORS[m], lw=0.8, alpha=0.8)
                    ax.plot(xs[0], vs[0], "o", color=COLORS[m], ms=4)
                    ax.plot(xs[-1], vs[-1], "s", color=COLORS[m], ms=4)
                if r.get("goal"):
                    top.plot(r["goal"][0], r["goal"][1], "*", color="tab:green", ms=9)
                    side.plot(r["goal"][0], r["goal"][2], "*", color="tab:green", ms=9)
                if r.get("object"):
                    top.plot(r["object"][0], r["object"][1], "x", color="k", ms=6)
                    side.plot(r["object"][0], r["object"][2], "x", color="k", ms=6)
            won = sum(r["success"] for r in rows)
            top.set_title(f"{t}, {m}\ntop (x-y), {won}/{len(rows)} solved", fontsize=8)
            side.set_title(f"{t}, {m}\nside (x-z)", fontsize=8)
            top.set_xlabel("x (m)", fontsize=8)
            top.set_ylabel("y (m)", fontsize=8)
            side.set_xlabel("x (m)", fontsize=8)
            side.set_ylabel("z (m)", fontsize=8)
            for ax in (top, side):
                ax.tick_params(labelsize=7)
    fig.suptitle(f"End-effector paths, goal {'hidden' if masking == 'on' else 'visible'}: "
                 "o start, square end, x object, * goal; solid = solved, dotted = not",
                 fontsize=10)
    save_figure(fig, out, dpi=90)
    return True


def learning_curves_figure(run, out):
    """The learner's critic loss and mean Q, each on its own axes, against its
    updates, and the actors' success over their last 20 episodes (training and
    evaluation) against seconds since the run's first row."""
    learners = sorted(glob.glob(os.path.join(run, "metrics", "learner-*.jsonl")))
    actors = sorted(glob.glob(os.path.join(run, "metrics", "actor-*.jsonl")))
    if not learners and not actors:
        return False
    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    panels = ((axes[0], "critic_loss", "critic loss (squared TD error)"),
              (axes[1], "mean_q", "mean Q of the sampled batch"))
    for path in learners:
        rows = read_jsonl(path)
        name = os.path.basename(path)[:-len(".jsonl")]
        xs = [r.get("update_step", r.get("step", i)) for i, r in enumerate(rows)]
        for ax, key, _ in panels:
            pts = [(x, r.get(key)) for x, r in zip(xs, rows) if isinstance(r.get(key), (int, float))]
            if pts:
                ax.plot(*zip(*pts), lw=0.8, label=name)
    t0 = None
    for path in actors:
        eps = [r for r in read_jsonl(path) if isinstance(r.get("success"), bool)]
        if not eps:
            continue
        t0 = min([r.get("t", 0) for r in eps] + ([t0] if t0 is not None else []))
        w = 20
        xs = [r.get("t", 0) - t0 for r in eps]
        ys = [sum(e["success"] for e in eps[max(0, i - w + 1):i + 1]) / (i + 1 - max(0, i - w + 1))
              for i in range(len(eps))]
        axes[2].plot(xs, ys, lw=0.8, label=os.path.basename(path)[:-len(".jsonl")])
    for ax, _, title in panels:
        ax.set_title("learner: " + title, fontsize=10)
        ax.set_xlabel("update")
    axes[2].set_title("actors: success over the last 20 episodes", fontsize=10)
    axes[2].set_xlabel("seconds since the first episode")
    axes[2].set_ylim(-0.05, 1.05)
    for ax in axes:
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
        else:
            ax.text(0.5, 0.5, "no rows", ha="center", transform=ax.transAxes)
    fig.tight_layout()
    save_figure(fig, out, dpi=100)
    return True


def pretraining_curves_figure(run, out, window=5):
    """The pretraining_series of the run as two panels; False without episodes."""
    series = pretraining_series(run, window)
    if not series:
        return False
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for task, s in series.items():
        for ax, key in ((axes[0], "return"), (axes[1], "success")):
            xs, ys = s[key]
            ax.plot(xs, ys, lw=1.2, marker="." if len(xs) < 30 else None, label=task)
    axes[0].set_title("return per evaluation episode (mean of the last %d)" % window)
    axes[1].set_title("success per evaluation episode (mean of the last %d)" % window)
    axes[1].set_ylim(-0.05, 1.05)
    for ax in axes:
        ax.set_xlabel("learner updates (of the policy that acted)")
        ax.legend(fontsize=7, loc="best")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, out, dpi=100)
    return True


def survival_figure(lives, out):
    """Fraction of lives succeeded against steps, per method (one panel per
    masking): the figure single-life work shows; a life that never succeeds
    keeps its curve below 1 at every step."""
    _, methods, maskings = groups(lives)
    fig, axes = plt.subplots(1, len(maskings), figsize=(6.5 * len(maskings), 4.2), squeeze=False)
    budget = max(r.get("max_steps") or r["steps"] for r in lives)
    grid = sorted({int(round(10 ** (i / 50))) for i in range(0, 50 * 6 + 1)
                   if 10 ** (i / 50) <= budget} | {budget})
    for ax, k in zip(axes[0], maskings):
        for m in methods:
            rows = select(lives, method=m, masking=k)
            if not rows:
                continue
            ys = lifestats.survival(rows, grid)
            lo, hi = lifestats.wilson(sum(r["success"] for r in rows), len(rows))
            ax.step(grid, ys, where="post", color=COLORS.get(m), lw=1.6,
                    label=f"{m}: {ys[-1]:.2f} [{lo:.2f}, {hi:.2f}] of {len(rows)}")
        ax.set_xscale("log")
        ax.set_xlim(1, budget)
        ax.set_ylim(0, 1.02)
        ax.set_xlabel("env steps into the life")
        ax.set_ylabel("fraction of lives succeeded")
        ax.set_title(f"Lives succeeded by step (goal {'hidden' if k == 'on' else 'visible'})",
                     fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", title="method: success [95 % interval] of lives",
                  title_fontsize=7)
    fig.tight_layout()
    save_figure(fig, out, dpi=110)


def novelty_figure(lives_by_novelty, novelties, methods, out):
    fig, ax = plt.subplots(figsize=(max(6, 1.3 * len(novelties)), 4))
    width = 0.8 / max(1, len(methods))
    for j, m in enumerate(methods):
        xs, ys = [], []
        for i, n in enumerate(novelties):
            rows = select(lives_by_novelty[n], method=m)
            if rows:
                xs.append(i + (j - (len(methods) - 1) / 2) * width)
                ys.append(sum(r["success"] for r in rows) / len(rows))
        ax.bar(xs, ys, width, color=COLORS.get(m), label=m)
    save_rate_bars(fig, ax, novelties, "success rate (all tasks)", "Single lives by novelty", out)


CAPTIONS = {
    "success_rate.png": "Share of lives solved per task, one bar per method (hatched: goal "
                        "hidden); read MT-QWALE's bar against fine-tune's on each task.",
    "steps_to_success.png": "Steps to the first success, over the lives solved (log scale): "
                            "marker = median, bar = interquartile range, faint dots = single "
                            "lives; lower is faster.",
    "survival.png": "Fraction of lives solved by each step into the life, per method: a curve "
                    "higher and further left solves more lives sooner; the legend gives the "
                    "final success with its 95 % interval.",
    "learning_curves.png": "Pretraining: the learner's critic loss and mean Q against its "
                           "updates, each on its own axes, and each actor's success over its "
                           "last 20 episodes against seconds since the first.",
    "pretraining_curves.png": "Pretraining per task: return (left) and success (right) of the "
                              "evaluation episodes against the learner updates of the policy "
                              "that acted; success should climb towards 1.",
}


def trajectory_caption(masking):
    return (f"End-effector paths per task, goal {'hidden' if masking == 'on' else 'visible'}, "
            "MT-QWALE beside fine-tune, top (x-y) and side (x-z) view: solid = solved, dotted "
            "= not; o start, square end, x object, * goal.")
