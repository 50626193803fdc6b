"""The report's tables as Markdown (summary.md and the page's sections): what
pretraining reached, each method's lives, the statistics (lifestats.py), the
screen, and the table across novelties."""
import json
import os
import statistics

from .. import lifestats
from ..paths import ROOT
from .rows import (METHOD_NAMES, METHOD_ORDER, SEED_NOVELTY, TASK_ORDER, groups, novelty_of,
                   ordered, rescued, select)


def screen_section(header, lives_all):
    """The screen: per task, the candidates the frozen prior ran and failed."""
    lines = ["## The screen", "",
             f"The frozen prior (`mt-sac-frozen`, prior {header['prior']}) over candidate "
             f"layouts, {header['max_steps']} steps each, novelty {header['novelty']}: the "
             "lives it fails are the hard set every method runs.", "",
             "| task | candidates | frozen fails | share (95 % interval) |", "|---|---|---|---|"]
    for t in ordered(header["screened"], TASK_ORDER):
        n, k = header["screened"][t], header["failed"].get(t, 0)
        lo, hi = lifestats.wilson(k, n)
        lines.append(f"| {t} | {n} | {k} | {k / n:.2f} [{lo:.2f}, {hi:.2f}] |")
    n, k = sum(header["screened"].values()), sum(header["failed"].values())
    lines.append(f"| **all** | {n} | {k} | {k / n:.2f} |")
    return "\n".join(lines) + "\n\n"


def summary(lives, run):
    tasks, methods, maskings = groups(lives)
    novelties = ", ".join(sorted({novelty_of(r) for r in lives}))
    where = os.path.abspath(run)
    if where.startswith(ROOT + os.sep):
        where = os.path.relpath(where, ROOT)  # a folder of the repository: no machine's path
    lines = [f"# Single-life summary: {where}", "",
             f"{len(lives)} lives, novelty {novelties}. Success = first success before the step limit; steps over "
             "successful lives (median, mean).", "",
             "| task | method | masking | lives | success | median steps | mean steps | step limit |",
             "|---|---|---|---|---|---|---|---|"]
    for t in tasks:
        for k in maskings:
            for m in methods:
                rows = select(lives, task=t, method=m, masking=k)
                if not rows:
                    continue
                ok = [r["steps_to_success"] for r in rows if r["success"]]
                limit = max(r["steps"] for r in rows if not r["success"]) if len(ok) < len(rows) else "-"
                med = f"{statistics.median(ok):.0f}" if ok else "—"
                mean = f"{statistics.mean(ok):.0f}" if ok else "—"
                lines.append(f"| {t} | {m} | {k} | {len(rows)} | {len(ok) / len(rows):.2f} | "
                             f"{med} | {mean} | {limit} |")
    lines += ["", "| method | masking | lives | success (all tasks) |", "|---|---|---|---|"]
    for k in maskings:
        for m in methods:
            rows = select(lives, method=m, masking=k)
            if rows:
                lines.append(f"| {m} | {k} | {len(rows)} | "
                             f"{sum(r['success'] for r in rows) / len(rows):.2f} |")
    return "\n".join(lines) + "\n"


def interval(lo, hi, fmt="{:.2f}"):
    return "[" + fmt.format(lo) + ", " + fmt.format(hi) + "]"


def statistics_section(lives):
    """Success with Wilson 95 % intervals per task and overall; MT-QWALE (and
    each other learner) against fine-tune, paired on the same lives: wins,
    exact McNemar p, the step ratio on lives both solve (median, bootstrap
    interval, Wilcoxon signed-rank p); steps to success with bootstrap
    intervals of the median."""
    tasks, methods, maskings = groups(lives)
    setups = sorted({(r.get("max_steps"), r.get("reward_scale"), r.get("prior")) for r in lives},
                    key=str)
    lines = ["## Statistics", "",
             "Rows made at (step budget, reward scale of every learner, prior): " +
             "; ".join(f"{a}, {b}, {c}" for a, b, c in setups) + ".", "",
             "Success with its Wilson 95 % interval; steps to success over the lives that "
             "succeeded, median with a bootstrap 95 % interval.", "",
             "| masking | task | method | lives | success | 95 % interval | median steps | "
             "its 95 % interval |", "|---|---|---|---|---|---|---|---|"]
    for k in maskings:
        for t in tasks + ["all"]:
            for m in methods:
                rows = select(lives, method=m, masking=k) if t == "all" else \
                    select(lives, task=t, method=m, masking=k)
                if not rows:
                    continue
                ok = [r["steps"] for r in rows if r["success"]]
                lo, hi = lifestats.wilson(len(ok), len(rows))
                med = f"{statistics.median(ok):.0f}" if ok else "—"
                ci = interval(*lifestats.bootstrap_median(ok), fmt="{:.0f}") if ok else "—"
                name = "**all**" if t == "all" else t
                lines.append(f"| {k} | {name} | {m} | {len(rows)} | {len(ok) / len(rows):.2f} | "
                             f"{interval(lo, hi)} | {med} | {ci} |")
    base = "mt-sac-finetune"
    others = [m for m in methods if m not in (base, "mt-sac-frozen")]
    if base in methods and others:
        lines += ["", f"Paired against {base}, on the lives both ran: *wins* are lives only "
                  "one of the two solved (exact McNemar p on them); the step ratio "
                  f"(method / {base}) is over the lives both solved (median, bootstrap 95 % "
                  "interval, Wilcoxon signed-rank p on the log ratios).", "",
                  "| masking | task | method | paired lives | success (method · fine-tune) | "
                  "wins · losses | McNemar p | both solved | median step ratio | its 95 % "
                  "interval | Wilcoxon p |", "|---|---|---|---|---|---|---|---|---|---|---|"]
        for k in maskings:
            for t in tasks + ["all"]:
                rows = select(lives, masking=k) if t == "all" else select(lives, task=t, masking=k)
                for m in others:
                    c = lifestats.comparison(rows, m, base)
                    if not c["lives"]:
                        continue
                    n = c["lives"]
                    ratio = f"{c['median_ratio']:.2f}" if "median_ratio" in c else "—"
                    ci = interval(*c["ratio_ci"]) if "ratio_ci" in c else "—"
                    pw = f"{c['p_wilcoxon']:.3g}" if "p_wilcoxon" in c else "—"
                    name = "**all**" if t == "all" else t
                    lines.append(f"| {k} | {name} | {m} | {n} | {c['success_a'] / n:.2f} · "
                                 f"{c['success_b'] / n:.2f} | {c['wins_a']} · {c['wins_b']} | "
                                 f"{c['p_mcnemar']:.3g} | {c['both_solved']} | {ratio} | {ci} | "
                                 f"{pw} |")
    return "\n".join(lines) + "\n"


def novelty_summary(lives_by_novelty):
    novelties = sorted(lives_by_novelty, key=lambda n: (n != SEED_NOVELTY, "+" not in n, n))
    methods = ordered([r["method"] for ls in lives_by_novelty.values() for r in ls], METHOD_ORDER)
    learners = [m for m in methods if m != "mt-sac-frozen"]
    rate = lambda rows: f"{sum(r['success'] for r in rows) / len(rows):.2f}" if rows else "—"
    mean_steps = lambda rows: (f"{statistics.mean(r['steps_to_success'] for r in rows if r['success']):.0f}"
                               if any(r["success"] for r in rows) else "—")
    lines = ["# Single lives by novelty", "",
             "Success = first success before the step limit. *Frozen fails*: the lives the "
             "frozen prior fails; *won*: how many of the same (task, seed) each learner wins. "
             "Mean steps over successful lives.", "",
             "| novelty | lives per method | " + " | ".join(methods) + " | frozen fails | " +
             " | ".join(f"{m} won" for m in learners) + " | " +
             " | ".join(f"{m} mean steps" for m in methods) + " |",
             "|---|---|" + "---|" * (2 * len(methods) + 1 + len(learners))]
    for n in novelties:
        ls = lives_by_novelty[n]
        per = {m: select(ls, method=m) for m in methods}
        fails = rescued(ls, learners[0])[0] if learners else 0
        won = [f"{rescued(ls, m)[1]}" for m in learners]
        lines.append(f"| {n} | {max(len(v) for v in per.values())} | " +
                     " | ".join(rate(per[m]) for m in methods) + f" | {fails} | " +
                     " | ".join(won) + " | " + " | ".join(mean_steps(per[m]) for m in methods) + " |")
    tasks = ordered([r["task"] for ls in lives_by_novelty.values() for r in ls], TASK_ORDER)
    lines += ["", "Successes per task (" + " · ".join(methods) + ", of the lives each ran):", "",
              "| task | " + " | ".join(novelties) + " |", "|---|" + "---|" * len(novelties)]
    for t in tasks:
        cells = []
        for n in novelties:
            rows = select(lives_by_novelty[n], task=t)
            n_lives = max([len(select(rows, method=m)) for m in methods] + [0])
            cells.append(" · ".join(str(sum(r["success"] for r in select(rows, method=m)))
                                    for m in methods) + f" (of {n_lives})" if n_lives else "—")
        lines.append(f"| {t} | " + " | ".join(cells) + " |")
    return novelties, methods, "\n".join(lines) + "\n"


def pretraining_line(run):
    """What the run's pretraining reached (RUN/eval.json, mtq-eval's), or None."""
    path = os.path.join(run, "eval.json")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        rows = json.load(f)
    ok, n = sum(r["successes"] for r in rows), sum(r["episodes"] for r in rows)
    if not n:
        return None
    return (f"Pretraining (MT-SAC over DDS, {len(rows)} tasks) reached {ok}/{n} = {ok / n:.2f} "
            f"success over {n // len(rows)} evaluation episodes a task (`eval.txt`).")


def takeaway(run, lives):
    """The page's first lines: what pretraining reached, then per method how
    many lives it solved and in how many steps (median over its successes)."""
    lines = ["## What this run shows", ""]
    pre = pretraining_line(run)
    if pre:
        lines += [pre, ""]
    n = len({lifestats.life_of(r) for r in lives})
    budgets = sorted({r.get("max_steps") for r in lives if r.get("max_steps")})
    priors = sorted({r["prior"] for r in lives if r.get("prior")})
    lines.append(f"{'Then ' if pre else ''}{n} single {'life' if n == 1 else 'lives'}"
                 + (f" of up to {budgets[-1]:,} steps" if budgets else "")
                 + ", objects moved, one life each, no resets"
                 + (f", from the prior {', '.join(priors)}" if priors else "") + ":")
    lines.append("")
    lines += ["| method | lives solved | median steps to success |", "|---|---:|---:|"]
    for method in [m for m in METHOD_ORDER if any(r["method"] == m for r in lives)]:
        rows = [r for r in lives if r["method"] == method]
        ok = sorted(r["steps"] for r in rows if r["success"])
        median = f"{statistics.median(ok):,.0f}" if ok else "-"
        lines.append(f"| {METHOD_NAMES.get(method, method)} | {len(ok)} of {len(rows)} | {median} |")
    return "\n".join(lines)
