"""Statistics of single lives, in plain Python (no SciPy on a minimal Debian;
the tests check every function against SciPy 1.10): a life is a Bernoulli
trial with a step count, censored at its budget when it fails. Two methods
run on the same lives are compared paired.

  wilson(k, n)                 score interval of a success rate
  newcombe(a, b, c, d)         interval of a paired difference of success rates
  mcnemar(b, c)                exact two-sided binomial test of b wins against c
  signed_rank(d) / wilcoxon(d) two-sided Wilcoxon signed-rank test
  bootstrap(xs, stat)          percentile-bootstrap replicates at a fixed seed
  kaplan_meier(times, solved)  fraction of lives not yet succeeded, censored
  rmst(curve, tau)             restricted mean steps to tau: area under it
  improvement(xs, ys)          probability of improvement (rliable)
  paired(rows, a, b)           the lives both methods ran, matched
  protocol_statistics(rows, a, b)  every statistic of the protocol, one dict

The statistics of the single-life protocol are fixed before the lives run:
the interval level, the bootstrap's repetitions and seed, the border of the
exact Wilcoxon test and the handling of zeros and ties are constants here.
"""
import bisect
import math
import random
import statistics

LEVEL = 0.95          # every interval of the protocol
REPS = 10_000         # resamples of every bootstrap
EXACT_MAX = 50        # the exact signed-rank distribution up to this many nonzero pairs
SEED_NOVELTY = "layout"  # as lives.SEED_NOVELTY: rows without a "novelty" are the seed's


def z_of(level):
    """The two-sided normal quantile of an interval level."""
    return statistics.NormalDist().inv_cdf(0.5 + level / 2)


Z95 = z_of(LEVEL)


def wilson(k, n, z=Z95):
    """(low, high) of the Wilson score interval for k successes of n."""
    if n <= 0:
        raise ValueError("wilson: no trials")
    if not 0 <= k <= n:
        raise ValueError("wilson: %d successes of %d" % (k, n))
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    # At k = 0 (k = n) the limit is 0 (1) exactly, whatever the rounding.
    return (0.0 if k == 0 else centre - half), (1.0 if k == n else centre + half)


def newcombe_phi(a, b, c, d):
    """Newcombe's correlation of the paired 2x2 table (a both succeed, b only
    the first, c only the second, d neither): (ad - bc) / sqrt of the four
    margins, 0 when a margin is empty; when ad > bc the numerator is made
    max(ad - bc - n/2, 0), so a positive cross product up to n/2 gives 0."""
    margins = (a + b) * (c + d) * (a + c) * (b + d)
    if margins == 0:
        return 0.0
    cross = a * d - b * c
    if cross > 0:
        cross = max(cross - (a + b + c + d) / 2, 0)
    return cross / math.sqrt(margins)


def _combined(x, y, phi):
    """sqrt(x^2 - 2 phi x y + y^2): two margins' distances joined by phi."""
    return math.sqrt(max(0.0, x * x - 2 * phi * x * y + y * y))


def newcombe(a, b, c, d, z=Z95):
    """(low, high) for p1 - p2 = (b - c) / n on paired outcomes, a both
    succeed, b only the first, c only the second, d neither.

    Newcombe, R. G. (1998), "Improved confidence intervals for the difference
    between binomial proportions based on paired data", Statistics in
    Medicine 17, 2635-2650, method 10 (the hybrid score interval): the Wilson
    limits (l1, u1) of p1 = (a + b)/n and (l2, u2) of p2 = (a + c)/n, joined
    by the correlation newcombe_phi():
      low  = theta - sqrt((p1 - l1)^2 - 2 phi (p1 - l1)(u2 - p2) + (u2 - p2)^2)
      high = theta + sqrt((u1 - p1)^2 - 2 phi (u1 - p1)(p2 - l2) + (p2 - l2)^2)
    Unlike the Wald interval it does not collapse when no life is discordant.
    Checked against Fagerland, Lydersen and Laake (2017), Statistical Analysis
    of Contingency Tables, ch. 8, on the Cavo et al. (2012) table."""
    if min(a, b, c, d) < 0:
        raise ValueError("newcombe: negative count in %r" % ((a, b, c, d),))
    n = a + b + c + d
    if n == 0:
        raise ValueError("newcombe: no paired lives")
    p1, p2 = (a + b) / n, (a + c) / n
    l1, u1 = wilson(a + b, n, z)
    l2, u2 = wilson(a + c, n, z)
    phi = newcombe_phi(a, b, c, d)
    theta = (b - c) / n
    low = theta - _combined(p1 - l1, u2 - p2, phi)
    high = theta + _combined(u1 - p1, p2 - l2, phi)
    return max(-1.0, low), min(1.0, high)


def binomial_two_sided(k, n):
    """Exact two-sided p of k of n under p = 1/2 (doubling the smaller tail)."""
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, i) for i in range(0, min(k, n - k) + 1)) / 2 ** n
    return min(1.0, 2 * tail)


def mcnemar(b, c):
    """Exact McNemar test (a sign test on the discordant lives): b lives only
    A wins, c only B wins. Lives both win or both lose carry no information."""
    return binomial_two_sided(b, b + c)


def percentile(sorted_values, q):
    """The q-quantile (0 <= q <= 1) of sorted values, interpolated linearly
    between order statistics (numpy.percentile's default), so that the
    interval does not depend on how the repetitions round."""
    if not sorted_values:
        raise ValueError("percentile: no values")
    h = (len(sorted_values) - 1) * q
    i = math.floor(h)
    if i + 1 >= len(sorted_values):
        return sorted_values[-1]
    return sorted_values[i] + (h - i) * (sorted_values[i + 1] - sorted_values[i])


def percentile_interval(sorted_replicates, level=LEVEL):
    """(low, high): the central `level` of a bootstrap distribution."""
    tail = (1 - level) / 2
    return percentile(sorted_replicates, tail), percentile(sorted_replicates, 1 - tail)


def bootstrap(values, stat, reps=REPS, seed=0):
    """The sorted values of stat over `reps` resamples (with replacement, of
    the same size) of values. One random.Random(seed) per call: the same
    values give the same replicates, whatever else was computed before."""
    if not values:
        raise ValueError("bootstrap: no values")
    rng = random.Random(seed)
    values = list(values)
    return sorted(stat(rng.choices(values, k=len(values))) for _ in range(reps))


def bootstrap_median(xs, reps=REPS, level=LEVEL, seed=0):
    """(low, high) percentile-bootstrap interval of the median of xs."""
    if not xs:
        raise ValueError("bootstrap_median: no values")
    return percentile_interval(bootstrap(xs, statistics.median, reps, seed), level)


def _ranks(values):
    """Average ranks (1-based) of values, ties sharing their mean rank."""
    order = sorted(range(len(values)), key=lambda i: values[i])
    ranks = [0.0] * len(values)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and values[order[j + 1]] == values[order[i]]:
            j += 1
        for k in range(i, j + 1):
            ranks[order[k]] = (i + j) / 2 + 1
        i = j + 1
    return ranks


def _tie_key(x):
    """|x| to 12 significant digits: a ratio and its inverse give logs whose
    sizes differ in the last bit, and they are the same effect: a tie."""
    return float("%.12g" % abs(x))


def _exact_p(ranks, w_plus):
    """Two-sided p of W+ by the exact distribution of rank sums over the 2^n
    sign patterns, ties included (ranks doubled, so half ranks stay integers)."""
    twice = [int(round(2 * r)) for r in ranks]
    total = sum(twice)
    counts = [1] + [0] * total
    for r in twice:
        for s in range(total, r - 1, -1):
            counts[s] += counts[s - r]
    w2 = int(round(2 * w_plus))
    low = min(w2, total - w2)
    return min(1.0, 2 * sum(counts[:low + 1]) / 2 ** len(ranks))


def _normal_p(ranks, w_plus):
    """Two-sided p of W+ by the normal approximation, with the tie correction
    of the variance and the continuity correction of 1/2."""
    n = len(ranks)
    mean = n * (n + 1) / 4
    ties = {}
    for r in ranks:
        ties[r] = ties.get(r, 0) + 1
    var = n * (n + 1) * (2 * n + 1) / 24 - sum(t ** 3 - t for t in ties.values()) / 48
    if var <= 0:
        return 1.0
    dev = abs(w_plus - mean) - 0.5
    return min(1.0, math.erfc(max(dev, 0.0) / math.sqrt(var) / math.sqrt(2)))


def signed_rank(diffs, method="auto"):
    """The two-sided Wilcoxon signed-rank test of diffs against 0, as a dict:
    n (nonzero differences), zeros_dropped, w_plus, p and the method used.
    Zero differences are dropped (Wilcoxon's convention, SciPy's
    zero_method='wilcox'); tied |d| share their mean rank. method "auto" is
    exact for up to EXACT_MAX nonzero differences (ties too: the exact
    distribution given the tied ranks), else "normal"."""
    if method not in ("auto", "exact", "normal"):
        raise ValueError("signed_rank: method %r is not auto, exact or normal" % (method,))
    d = [x for x in diffs if x != 0]
    out = {"n": len(d), "zeros_dropped": len(diffs) - len(d)}
    if not d:
        return dict(out, w_plus=0.0, p=1.0, method="none")
    ranks = _ranks([_tie_key(x) for x in d])
    w_plus = sum(r for r, x in zip(ranks, d) if x > 0)
    if method == "auto":
        method = "exact" if len(d) <= EXACT_MAX else "normal"
    p = _exact_p(ranks, w_plus) if method == "exact" else _normal_p(ranks, w_plus)
    return dict(out, w_plus=w_plus, p=p, method=method)


def wilcoxon(diffs, method="auto"):
    """(W+, p) of signed_rank(diffs, method)."""
    t = signed_rank(diffs, method)
    return t["w_plus"], t["p"]


def log_ratios(steps_pairs):
    """log(steps_a / steps_b) of each life both solved: the paired effect on
    steps, symmetric in the two methods (a ratio and its inverse are opposite)."""
    return [math.log(sa / sb) for sa, sb in steps_pairs]


def life_of(row):
    """The life a row belongs to, whatever the method: (task, seed, masking)."""
    return row["task"], row["seed"], row["masking"]


def novelty_of(row):
    """A row's novelty; none (or "") is the seed's, as in lives.life_key."""
    return row.get("novelty") or SEED_NOVELTY


def precision_of(row):
    """The precision of a row's learner products; rows without one are fp32."""
    return row.get("precision") or "fp32"


def salt_of(row):
    """The action stream of a frozen life, 0 for the screen's (the row field
    action_salt, as storage::SaltKeySuffix reads it; "salt" alike)."""
    return row.get("action_salt") or row.get("salt") or 0


def pair_key(row):
    """The life a row is of, for pairing two methods: (task, seed, masking)
    and the setup it ran under (prior checksum, step budget, novelty, the
    products' precision), so that rows of another prior, budget or precision
    never pair. A salt (a frozen rerun on another action stream) draws the
    same life again: not in the key."""
    life = (row["task"], row["seed"], row["masking"])
    setup = (row.get("prior") or None, row.get("max_steps"), novelty_of(row), precision_of(row))
    return life + setup


def _key_order(item):
    """Sort key of a pair_key item; None (a field a row lacks) sorts first."""
    return [(v is not None, v if v is not None else 0) for v in item[0]]


def _replaces(row, kept):
    """Whether row replaces `kept`, its method's row of the same life: a
    salted rerun (a fresh draw of the life) over an unsalted row, such as a
    frozen screen row that is there because it failed; else the first stays."""
    return salt_of(row) != 0 and salt_of(kept) == 0


def pairing(rows, a, b):
    """{"pairs": [(row of a, row of b)] in life order, "unpaired": rows of a
    or b whose life (pair_key) the other method has no row of, "duplicates":
    further rows of a method for a life it already has}."""
    if a == b:
        raise ValueError("pairing: a method against itself (%r)" % (a,))
    by, duplicates = {}, 0
    for r in rows:
        if r["method"] not in (a, b):
            continue
        slot = by.setdefault(pair_key(r), {})
        if r["method"] in slot:
            duplicates += 1
            if not _replaces(r, slot[r["method"]]):
                continue
        slot[r["method"]] = r
    pairs = [(v[a], v[b]) for _, v in sorted(by.items(), key=_key_order) if len(v) == 2]
    unpaired = sum(1 for v in by.values() if len(v) == 1)
    return {"pairs": pairs, "unpaired": unpaired, "duplicates": duplicates}


def paired(rows, a, b):
    """[(row of a, row of b)] for every life both methods ran, in life order."""
    return pairing(rows, a, b)["pairs"]


def survival(rows, grid):
    """For each step s of grid: the fraction of rows that succeeded within s
    steps (a failed life counts as not succeeded at any step: censored)."""
    n = len(rows)
    if n == 0:
        return [0.0 for _ in grid]
    done = sorted(r["steps"] for r in rows if r["success"])
    out, i = [], 0
    for s in grid:
        while i < len(done) and done[i] <= s:
            i += 1
        out.append(i / n)
    return out


def comparison(rows, a, b):
    """The paired comparison of methods a and b on the lives both ran: a dict
    with lives, wins of each, McNemar p, and on the lives both solve the step
    ratios a/b (median, bootstrap interval) and the signed-rank p of
    log(steps_a) - log(steps_b)."""
    match = pairing(rows, a, b)
    pairs = match["pairs"]
    wins_a = sum(1 for x, y in pairs if x["success"] and not y["success"])
    wins_b = sum(1 for x, y in pairs if y["success"] and not x["success"])
    both = [(x["steps"], y["steps"]) for x, y in pairs if x["success"] and y["success"]]
    out = {"lives": len(pairs), "unpaired": match["unpaired"], "wins_a": wins_a,
           "wins_b": wins_b, "success_a": sum(1 for x, _ in pairs if x["success"]),
           "success_b": sum(1 for _, y in pairs if y["success"]),
           "p_mcnemar": mcnemar(wins_a, wins_b), "both_solved": len(both)}
    if both:
        ratios = [sa / sb for sa, sb in both]
        out["median_ratio"] = statistics.median(ratios)
        out["ratio_ci"] = bootstrap_median(ratios)
        # log of the ratio: equal ratios give equal values, so ties rank as ties
        out["p_wilcoxon"] = wilcoxon(log_ratios(both))[1]
    return out


# Censoring-aware steps: every life, a failure censored at its budget.

def kaplan_meier(times, solved):
    """Product-limit estimate of S(t), the fraction of lives not yet
    succeeded after t steps: a solved life is an event at its time, the
    others are censored at theirs (a failure at its budget); an event and a
    censoring at the same step count the event first. A dict of lists at
    each step with a success: times, survival (S just after it), at_risk,
    events."""
    if len(times) != len(solved):
        raise ValueError("kaplan_meier: %d times, %d flags" % (len(times), len(solved)))
    if not times:
        raise ValueError("kaplan_meier: no lives")
    lives = sorted(zip(times, solved))
    curve = {"times": [], "survival": [], "at_risk": [], "events": []}
    s, i = 1.0, 0
    while i < len(lives):
        t, at_risk = lives[i][0], len(lives) - i
        j = i
        while j < len(lives) and lives[j][0] == t:
            j += 1
        events = sum(1 for _, ok in lives[i:j] if ok)
        if events:
            s *= 1 - events / at_risk
            for name, v in zip(curve, (t, s, at_risk, events)):
                curve[name].append(v)
        i = j
    return curve


def rmst(curve, tau):
    """Restricted mean steps to tau: the area under the step function S of a
    kaplan_meier() curve from 0 to tau (S is 1 before the first success)."""
    area, last, s = 0.0, 0, 1.0
    for t, after in zip(curve["times"], curve["survival"]):
        if t > tau:
            break
        area += s * (t - last)
        last, s = t, after
    return area + s * (tau - last)


def solved_within(row, tau):
    """Steps to success of a life that succeeded within tau steps, else None."""
    return row["steps"] if row["success"] and row["steps"] <= tau else None


def censored_time(row, tau):
    """A life's time on the curve to tau: its steps if it succeeded within
    tau, else the step it is censored at, its budget (at most tau)."""
    t = solved_within(row, tau)
    return t if t is not None else min(row.get("max_steps") or tau, tau)


def life_curve(rows, tau):
    """kaplan_meier() of rows with their budgets, to tau."""
    return kaplan_meier([censored_time(r, tau) for r in rows],
                        [solved_within(r, tau) is not None for r in rows])


def budget_of(pairs, budget=None):
    """tau, the budget of the censoring-aware statistics: `budget`, or else
    the smallest max_steps of the paired rows; never past a row's own budget
    (its curve is not observed beyond)."""
    known = {r["max_steps"] for pair in pairs for r in pair if r.get("max_steps")}
    if budget is None:
        if not known or any(not r.get("max_steps") for pair in pairs for r in pair):
            raise ValueError("budget: a row without max_steps, and no budget given")
        return min(known)
    if budget <= 0:
        raise ValueError("budget: %r steps" % (budget,))
    if known and budget > min(known):
        raise ValueError("budget %d exceeds the max_steps %d of some lives: their curves "
                         "stop there" % (budget, min(known)))
    return budget


# Probability of improvement (rliable: Agarwal et al., NeurIPS 2021).

def life_score(row, tau):
    """A life's rank, higher better: a success within tau beats any failure,
    of two successes the one of fewer steps is better, two failures tie."""
    t = solved_within(row, tau)
    return 0 if t is None else tau + 1 - t


def improvement(xs, ys):
    """P(X > Y) + P(X = Y) / 2 for X drawn from xs and Y from ys: the
    Mann-Whitney U of xs over ys divided by len(xs) * len(ys), rliable's
    probability of improvement on one task."""
    if not xs or not ys:
        raise ValueError("improvement: %d and %d scores" % (len(xs), len(ys)))
    ys = sorted(ys)
    wins = 0.0
    for x in xs:
        below = bisect.bisect_left(ys, x)
        wins += below + (bisect.bisect_right(ys, x) - below) / 2
    return wins / (len(xs) * len(ys))


def _mean_improvement(strata):
    """Mean over tasks of improvement(scores of a, scores of b)."""
    return statistics.fmean(improvement([x for x, _ in v], [y for _, y in v])
                            for v in strata.values())


def stratified_improvement(strata, reps=REPS, level=LEVEL, seed=0):
    """(estimate, (low, high)) of the probability of improvement averaged over
    tasks, strata = {task: [(score a, score b) of each paired life]}. The
    bootstrap resamples the paired lives within each task (every replicate
    keeps each task's number of lives; rliable resamples each method's runs
    apart, having no pairs)."""
    if not strata or not all(strata.values()):
        raise ValueError("stratified_improvement: a task without lives")
    strata = {t: strata[t] for t in sorted(strata)}
    rng = random.Random(seed)
    reps_ = sorted(_mean_improvement({t: rng.choices(v, k=len(v)) for t, v in strata.items()})
                   for _ in range(reps))
    return _mean_improvement(strata), percentile_interval(reps_, level)


# The protocol: every statistic of a against b, fixed in advance.

def rate(k, n):
    """k of n with its Wilson interval."""
    lo, hi = wilson(k, n)
    return {"k": k, "n": n, "rate": k / n, "interval": [lo, hi]}


def success_section(pairs):
    """Success of each method, the paired difference a - b (Newcombe) and
    the exact McNemar p on the discordant lives."""
    n = len(pairs)
    a_only = sum(1 for x, y in pairs if x["success"] and not y["success"])
    b_only = sum(1 for x, y in pairs if y["success"] and not x["success"])
    both = sum(1 for x, y in pairs if x["success"] and y["success"])
    lo, hi = newcombe(both, a_only, b_only, n - both - a_only - b_only)
    return {"a": rate(both + a_only, n), "b": rate(both + b_only, n),
            "difference": {"estimate": (a_only - b_only) / n, "interval": [lo, hi],
                           "method": "Newcombe 1998, method 10"},
            "a_only": a_only, "b_only": b_only, "p_mcnemar": mcnemar(a_only, b_only)}


def steps_section(pairs, seed):
    """Steps on the lives both solve: the median log ratio a/b, its ratio and
    bootstrap interval, and the signed-rank test of the log ratios."""
    both = [(x["steps"], y["steps"]) for x, y in pairs if x["success"] and y["success"]]
    if not both:
        return {"lives": 0, "median_log_ratio": None, "ratio": None,
                "log_ratio_interval": None, "ratio_interval": None, "wilcoxon": None}
    d = log_ratios(both)
    med = statistics.median(d)
    lo, hi = percentile_interval(bootstrap(d, statistics.median, seed=seed))
    return {"lives": len(both), "median_log_ratio": med, "ratio": math.exp(med),
            "log_ratio_interval": [lo, hi], "ratio_interval": [math.exp(lo), math.exp(hi)],
            "wilcoxon": signed_rank(d)}


def rmst_section(pairs, tau, seed):
    """Restricted mean steps to tau of each method (area under its curve) and
    the paired difference a - b of min(steps, tau) (a failure counts tau),
    with a bootstrap interval over the paired lives."""
    diffs = [censored_time(x, tau) - censored_time(y, tau) for x, y in pairs]
    lo, hi = percentile_interval(bootstrap(diffs, statistics.fmean, seed=seed))
    return {"budget": tau, "a": rmst(life_curve([x for x, _ in pairs], tau), tau),
            "b": rmst(life_curve([y for _, y in pairs], tau), tau),
            "difference": statistics.fmean(diffs), "interval": [lo, hi]}


def section(pairs, tau, seed):
    """Every statistic of one set of paired lives, each life alike."""
    scores = [(life_score(x, tau), life_score(y, tau)) for x, y in pairs]
    poi, (lo, hi) = stratified_improvement({"": scores}, seed=seed)
    return {"lives": len(pairs), "success": success_section(pairs),
            "steps_both_solved": steps_section(pairs, seed),
            "survival": {"a": life_curve([x for x, _ in pairs], tau),
                         "b": life_curve([y for _, y in pairs], tau)},
            "rmst": rmst_section(pairs, tau, seed),
            "probability_of_improvement": {"estimate": poi, "interval": [lo, hi]}}


def by_task(pairs):
    """{task: its pairs}, tasks sorted: the strata of the task-balanced figures."""
    out = {}
    for x, y in pairs:
        out.setdefault(x["task"], []).append((x, y))
    return {t: out[t] for t in sorted(out)}


def task_balanced(per_task, tasks, tau, seed):
    """The figures of each task averaged over tasks (every task counts
    alike), the probability of improvement with a stratified interval."""
    def mean(get):
        return statistics.fmean(get(s) for s in per_task.values())
    strata = {t: [(life_score(x, tau), life_score(y, tau)) for x, y in v]
              for t, v in tasks.items()}
    poi, (lo, hi) = stratified_improvement(strata, seed=seed)
    return {"weighting": "task-balanced: the mean over tasks of each task's figure",
            "tasks": len(per_task),
            "success_a": mean(lambda s: s["success"]["a"]["rate"]),
            "success_b": mean(lambda s: s["success"]["b"]["rate"]),
            "difference": mean(lambda s: s["success"]["difference"]["estimate"]),
            "rmst_a": mean(lambda s: s["rmst"]["a"]), "rmst_b": mean(lambda s: s["rmst"]["b"]),
            "rmst_difference": mean(lambda s: s["rmst"]["difference"]),
            "probability_of_improvement": {"estimate": poi, "interval": [lo, hi]}}


def protocol_statistics(rows, a, b, budget=None, seed=0):
    """The preregistered statistics of method a against method b on the
    lives both ran (pairing()), as a JSON-serialisable dict: a, b, lives,
    unpaired, duplicates, budget (tau), level, bootstrap, wilcoxon (the
    conventions), overall (section(): every paired life alike), task_balanced
    (the mean over tasks) and per_task ({task: section()}). `budget` (else the
    smallest max_steps) is the tau of the censoring-aware statistics and of
    the probability of improvement; `seed` seeds every bootstrap."""
    match = pairing(rows, a, b)
    pairs = match["pairs"]
    if not pairs:
        raise ValueError("protocol_statistics: no life that both %s and %s ran (%d rows "
                         "unpaired)" % (a, b, match["unpaired"]))
    tau = budget_of(pairs, budget)
    tasks = by_task(pairs)
    per_task = {t: section(v, tau, seed) for t, v in tasks.items()}
    overall = dict(section(pairs, tau, seed),
                   weighting="hard-set weighted: all paired lives pooled, each life alike")
    return {"a": a, "b": b, "lives": len(pairs), "unpaired": match["unpaired"],
            "duplicates": match["duplicates"], "budget": tau, "level": LEVEL,
            "bootstrap": {"reps": REPS, "seed": seed, "interval": "percentile"},
            "wilcoxon": {"exact_max": EXACT_MAX, "zeros": "dropped (zero_method='wilcox')",
                         "ties": "mean ranks; exact distribution given them"},
            "overall": overall, "task_balanced": task_balanced(per_task, tasks, tau, seed),
            "per_task": per_task}
