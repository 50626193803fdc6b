"""Statistics of single lives, in plain Python (no SciPy on a minimal Debian):
a life is a Bernoulli trial with a step count, censored at its budget when it
fails. Two methods run on the same lives are compared paired.

  wilson(k, n)               95 % score interval of a success rate
  mcnemar(b, c)              exact two-sided binomial test of b wins against c
  bootstrap_median(xs)       percentile bootstrap interval of a median
  wilcoxon(diffs)            two-sided signed-rank test (exact for n <= 25)
  survival(rows, grid)       fraction of lives succeeded by each step
  paired(rows, a, b)         the lives both methods ran, matched
"""
import math
import random
import statistics

Z95 = 1.959963984540054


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
    return max(0.0, centre - half), min(1.0, centre + half)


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


def bootstrap_median(xs, reps=4000, level=0.95, seed=0):
    """(low, high) percentile-bootstrap interval of the median of xs."""
    if not xs:
        raise ValueError("bootstrap_median: no values")
    rng = random.Random(seed)
    n = len(xs)
    meds = sorted(statistics.median(rng.choices(xs, k=n)) for _ in range(reps))
    lo = meds[int(math.floor((1 - level) / 2 * reps))]
    hi = meds[min(reps - 1, int(math.ceil((1 + level) / 2 * reps)) - 1)]
    return lo, hi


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


def wilcoxon(diffs):
    """(W+, p) of the two-sided Wilcoxon signed-rank test of diffs against 0.
    Zero differences are dropped (Wilcoxon's convention). Exact by the
    distribution of rank sums for n <= 25 (ranks doubled, so ties' half ranks
    stay integers), else the normal approximation with the tie correction."""
    d = [x for x in diffs if x != 0]
    n = len(d)
    if n == 0:
        return 0.0, 1.0
    ranks = _ranks([abs(x) for x in d])
    w_plus = sum(r for r, x in zip(ranks, d) if x > 0)
    total = n * (n + 1) / 2
    if n <= 25:
        twice = [int(round(2 * r)) for r in ranks]
        counts = {0: 1}
        for r in twice:
            nxt = dict(counts)
            for s, c in counts.items():
                nxt[s + r] = nxt.get(s + r, 0) + c
            counts = nxt
        w2 = int(round(2 * w_plus))
        mirror = int(round(2 * total)) - w2
        low = min(w2, mirror)
        tail = sum(c for s, c in counts.items() if s <= low) / 2 ** n
        return w_plus, min(1.0, 2 * tail)
    mean = total / 2
    ties = {}
    for r in ranks:
        ties[r] = ties.get(r, 0) + 1
    var = n * (n + 1) * (2 * n + 1) / 24 - sum(t ** 3 - t for t in ties.values()) / 48
    z = (abs(w_plus - mean) - 0.5) / math.sqrt(var) if var > 0 else 0.0
    return w_plus, min(1.0, math.erfc(max(z, 0.0) / math.sqrt(2)))


def life_of(row):
    """The life a row belongs to, whatever the method: (task, seed, masking)."""
    return row["task"], row["seed"], row["masking"]


def paired(rows, a, b):
    """[(row of a, row of b)] for every life both methods ran, in life order."""
    by = {}
    for r in rows:
        if r["method"] in (a, b):
            by.setdefault(life_of(r), {})[r["method"]] = r
    return [(v[a], v[b]) for k, v in sorted(by.items()) if a in v and b in v]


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
    pairs = paired(rows, a, b)
    wins_a = sum(1 for x, y in pairs if x["success"] and not y["success"])
    wins_b = sum(1 for x, y in pairs if y["success"] and not x["success"])
    both = [(x["steps"], y["steps"]) for x, y in pairs if x["success"] and y["success"]]
    out = {"lives": len(pairs), "wins_a": wins_a, "wins_b": wins_b,
           "success_a": sum(1 for x, _ in pairs if x["success"]),
           "success_b": sum(1 for _, y in pairs if y["success"]),
           "p_mcnemar": mcnemar(wins_a, wins_b), "both_solved": len(both)}
    if both:
        ratios = [sa / sb for sa, sb in both]
        out["median_ratio"] = statistics.median(ratios)
        out["ratio_ci"] = bootstrap_median(ratios)
        # log of the ratio: equal ratios give equal values, so ties rank as ties
        out["p_wilcoxon"] = wilcoxon([math.log(sa / sb) for sa, sb in both])[1]
    return out
