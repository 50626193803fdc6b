"""The single-life protocol's report, regenerated from the committed rows alone:
what each leg has done and what remains (with its cost from the measured
wall_s), and per leg the statistics the protocol file fixes
(lifestats.protocol_statistics), overall and per task, with a Kaplan-Meier
figure. Writes ROWS/REPORT.md, ROWS/REPORT.json (REPORT: the file's `report`,
"report" by default) and ROWS/survival-LEG.png."""
import json
import os
import statistics

from . import lifestats
from .protocol import committed, plan, row_key, status
from .paths import ROOT

NAMES = {"mt-qwale": "MT-QWALE", "mt-sac-finetune": "fine-tune", "mt-sac-frozen": "frozen",
         "mt-qwale-uniform-weights": "MT-QWALE, uniform weights"}


def name(method):
    base, _, precision = method.partition("@")
    return NAMES.get(base, base) + (" (%s)" % precision if precision else "")


def effective_rows(proto, sid, budget):
    """The rows of stratum sid at budget, one per (life, method) that has
    one: at the first budget its own rows; at the second, a life's rerun
    there, else its first-stage row where that one succeeded (a success
    within the first budget is one within the second), marked `stage`."""
    budgets = proto.budgets(sid)  # none for a stratum only read (rows_from)
    rows = committed(proto, sid, budget)
    if budgets and budget != budgets[0]:
        for key, r in committed(proto, sid, budgets[0]).items():
            if r["success"] and key not in rows:
                rows[key] = dict(r, max_steps=budget, stage=budgets[0])
    out = list(rows.values())
    precision = proto.strata[sid].get("precision", "fp32")
    if precision != "fp32":  # an arm of its own beside rows_from's fp32 rows of its lives
        out = [dict({k: v for k, v in r.items() if k != "precision"},
                    method="%s@%s" % (r["method"], precision)) for r in out]
    other = proto.strata[sid].get("rows_from")
    if other:  # the other stratum's rows of this one's lives (its methods' rows of them)
        lives = {(r["task"], r["seed"], r["masking"]) for r in out}
        out += [r for r in effective_rows(proto, other, budget)
                if (r["task"], r["seed"], r["masking"]) in lives]
    return out


def fmt_rate(s):
    lo, hi = s["interval"]
    return "%d/%d = %.2f [%.2f, %.2f]" % (s["k"], s["n"], s["rate"], lo, hi)


def fmt_interval(x, iv, digits=2):
    if x is None:
        return "-"
    f = "%%.%df [%%.%df, %%.%df]" % (digits, digits, digits)
    return f % (x, iv[0], iv[1])


def frozen_rate(rows, lives):
    frozen = [r for r in rows if r["method"] == "mt-sac-frozen" and
              (r["task"], r["seed"]) in lives]
    if not frozen:
        return "-"
    k = sum(r["success"] for r in frozen)
    lo, hi = lifestats.wilson(k, len(frozen))
    return "%d/%d = %.2f [%.2f, %.2f]" % (k, len(frozen), k / len(frozen), lo, hi)


def leg_statistics(proto, sid, budget):
    """(rows, statistics dict or None) of one leg."""
    st = proto.doc["statistics"]
    rows = effective_rows(proto, sid, budget)
    a, b = proto.strata[sid].get("compare", st["compare"])
    try:
        stats = lifestats.protocol_statistics(rows, a, b, budget=budget,
                                              seed=st["bootstrap_seed"])
    except ValueError:
        stats = None
    return rows, stats


def headline(leg, stats, rows):
    o = stats["overall"]
    s, steps, rm = o["success"], o["steps_both_solved"], o["rmst"]
    lives = {(x["task"], x["seed"]) for x in rows if x["method"] == stats["a"]}
    poi = o["probability_of_improvement"]
    return "| %s | %s / %s | %d | %s | %s | %s | %s | %.3f | %s (%d) | %s | %s | %s |" % (
        leg, name(stats["a"]), name(stats["b"]), stats["lives"], fmt_rate(s["a"]), fmt_rate(s["b"]), frozen_rate(rows, lives),
        fmt_interval(s["difference"]["estimate"], s["difference"]["interval"]), s["p_mcnemar"],
        fmt_interval(steps["ratio"], steps["ratio_interval"]), steps["lives"],
        "-" if not steps["wilcoxon"] else "%.3f" % steps["wilcoxon"]["p"],
        "%.0f / %.0f, %s" % (rm["a"], rm["b"], fmt_interval(rm["difference"], rm["interval"], 0)),
        fmt_interval(poi["estimate"], poi["interval"]))


def task_table(stats, rows):
    a, b = name(stats["a"]), name(stats["b"])
    out = ["| task | lives | %s | %s | frozen | median steps (%s / %s, solved) |" % (a, b, a, b),
           "|---|---:|---|---|---|---|"]
    for task, sec in stats["per_task"].items():
        lives = {(x["task"], x["seed"]) for x in rows if x["task"] == task}
        med = []
        for m in (stats["a"], stats["b"]):
            steps = [x["steps"] for x in rows if x["task"] == task and x["method"] == m and
                     x["success"]]
            med.append("%d" % statistics.median(steps) if steps else "-")
        out.append("| %s | %d | %s | %s | %s | %s |" % (
            task, sec["lives"], fmt_rate(sec["success"]["a"]), fmt_rate(sec["success"]["b"]),
            frozen_rate(rows, lives), " / ".join(med)))
    tb = stats["task_balanced"]
    out.append("")
    out.append("Task-balanced (the mean over %d tasks): %s %.2f, %s %.2f, difference "
               "%+.2f; restricted mean steps %.0f / %.0f; probability of improvement %s." % (
                   tb["tasks"], a, tb["success_a"], b, tb["success_b"], tb["difference"],
                   tb["rmst_a"], tb["rmst_b"], fmt_interval(tb["probability_of_improvement"]["estimate"],
                                              tb["probability_of_improvement"]["interval"])))
    return out


def survival_figure(path, stats, budget, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4))
    for key, m in (("a", stats["a"]), ("b", stats["b"])):
        curve = stats["overall"]["survival"][key]  # Kaplan-Meier: S just after each success
        xs = [0] + curve["times"] + [budget]
        done = [1 - x for x in curve["survival"]]
        ys = [0] + done + [done[-1] if done else 0]
        won = stats["overall"]["success"][key]
        ax.step(xs, ys, where="post", label="%s: %d of %d lives" % (name(m), won["k"], won["n"]))
    ax.set_xlim(0, budget)
    ax.set_ylim(0, 1)
    ax.set_xlabel("steps of the life")
    ax.set_ylabel("fraction of lives succeeded")
    ax.set_title(title, fontsize=10)
    ax.legend(loc="best")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def cost_line(proto, e, sid, budget):
    """Remaining core-hours of a leg at its committed rows' mean wall_s per
    method (a life's row of each method), or '?' without rows."""
    pairs = plan(proto, sid, budget)
    if pairs is None or not e["committed"]:
        return "?"
    done = committed(proto, sid, budget)
    mean = {}
    for r in done.values():
        mean.setdefault(r["method"], []).append(r.get("wall_s", 0))
    left = 0.0
    for life, m in pairs:
        if row_key(life, m, proto, proto.strata[sid]) not in done:
            if m not in mean:
                return "?"
            left += statistics.fmean(mean[m])
    return "%.1f" % (left / 3600)


FREE_CORE_STEPS_PER_S = 287  # a learner life on one free core (docs/performance.md, --jobs 1)


def bound_line(proto, sid, budget):
    """At most how many core-hours the leg's remaining rows take: every
    learner life to its budget at a free core's rate (frozen's cost nothing
    beside them); '?' before the leg can be planned."""
    pairs = plan(proto, sid, budget)
    if pairs is None:
        return "?"
    done = committed(proto, sid, budget)
    left = sum(1 for life, m in pairs if m != "mt-sac-frozen" and
               row_key(life, m, proto, proto.strata[sid]) not in done)
    return "%.1f" % (left * budget / FREE_CORE_STEPS_PER_S / 3600)


def steps_rate(proto):
    """Median env steps per wall second of the committed learner rows."""
    rates = [r["steps"] / r["wall_s"] for sid, budget in proto.legs
             for r in committed(proto, sid, budget).values()
             if r["method"] != "mt-sac-frozen" and r.get("wall_s")]
    return statistics.median(rates) if rates else None


def write_report(proto):
    out_dir = proto.rows_dir
    os.makedirs(out_dir, exist_ok=True)
    lines = ["# %s: where it stands" % proto.doc.get("title", "The single-life protocol"), "",
             "Regenerated by `launch/mtq protocol report` from the committed rows under `%s` "
             "(protocol `%s`); every statistic is the protocol file's (`lifestats.py`, "
             "`protocol_statistics`). Rows of the second budget include the first stage's "
             "successes, which a longer life repeats." % (
                 os.path.relpath(out_dir, ROOT), os.path.relpath(proto.path, ROOT)), "",
             "## Done and remaining", "",
             "| leg | what | (life, method) rows planned | committed | remaining | core-h "
             "committed | core-h left at the committed rate | core-h left at most, free core |",
             "|---|---|---:|---:|---:|---:|---:|---:|"]
    for e, (sid, budget) in zip(status(proto), proto.legs):
        lines.append("| %s | %s | %s | %d | %s | %.1f | %s | %s |" % (
            e["leg"], e["title"], "after " + e["waits_for"] if e["planned"] is None else e["planned"],
            e["committed"], "-" if e["remaining"] is None else e["remaining"], e["wall_s"] / 3600,
            cost_line(proto, e, sid, budget), bound_line(proto, sid, budget)))
    rate = steps_rate(proto)
    if rate:
        lines += ["", "The committed learner rows ran at a median of %.0f env steps a second (wall "
                  "time, so as loaded as their machine was); a learner life on a free core runs "
                  "at %d (docs/performance.md), which the last column assumes for every remaining "
                  "learner life to its budget." % (rate, FREE_CORE_STEPS_PER_S)]
    lines += ["", "## Paired comparisons", "",
              "A against B on the lives both ran (MT-QWALE against fine-tune, unless the stratum "
              "names another pair). Success k/n with Wilson 95 %% intervals; the difference "
              "(A minus B) "
              "with Newcombe's paired interval and the exact McNemar p; steps on lives both solve "
              "as the median ratio (A / B) of paired steps with its bootstrap "
              "interval (%d repetitions, seed %d) and the signed-rank p; restricted mean steps to "
              "the budget (a failure counts the budget) and their paired difference; the "
              "probability that A's life goes better (rliable). Pooled over all paired "
              "lives (hard-set weighted)." % (proto.doc["statistics"]["bootstrap_reps"],
                                              proto.doc["statistics"]["bootstrap_seed"]), "",
              "| leg | A / B | paired lives | A | B | frozen (salted) | difference | "
              "McNemar p | step ratio (lives) | Wilcoxon p | restricted mean steps, difference | "
              "P(improvement) |", "|---|---|---:|---|---|---|---|---:|---|---:|---|---|"]
    per_leg, report = [], {}
    for sid, budget in proto.legs:
        rows, stats = leg_statistics(proto, sid, budget)
        if stats is None:
            continue
        leg = "%s@%d" % (sid, budget)
        lines.append(headline(leg, stats, rows))
        report[leg] = stats
        per_leg.append((leg, sid, budget, rows, stats))
    if not per_leg:
        lines.append("| (no leg has a life both methods ran yet) | | | | | | | | | | | |")
    for leg, sid, budget, rows, stats in per_leg:
        title = "%s: %s, %d-step lives" % (leg, proto.strata[sid].get("title", ""), budget)
        png = "survival-%s-%d.png" % (sid, budget)
        survival_figure(os.path.join(out_dir, png), stats, budget, title)
        lines += ["", "## %s" % title, ""] + task_table(stats, rows) + ["", "![%s](%s)" % (
            title, png)]
    stem = proto.doc.get("report", "report")
    with open(os.path.join(out_dir, stem + ".md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(out_dir, stem + ".json"), "w") as f:
        json.dump(report, f, indent=1, sort_keys=True)
    print("mtq: protocol: report in %s" % os.path.relpath(os.path.join(out_dir, stem + ".md"), ROOT))
    return 0
