#!/bin/bash
# Side by side: PyTorch yardstick vs mtq-bench learner, alternated, N rounds per
# batch size and thread count; prints one JSON line per run and a summary with
# the best run of each (the most robust figure on a machine shared with others).
#   [THREADS="1 2"] bench/learner_vs_torch.sh BUILD_DIR [ROUNDS] [BATCHES...]
# THREADS (default 1): the thread counts to run both at (mtq: learner.threads,
# 1 or 2; torch: torch.set_num_threads). The summary sets each against the
# other at the same count, mtq's two threads against its one, and mtq's best
# against torch at its best thread count.
set -euo pipefail
build=${1:-build}
rounds=${2:-5}
shift 2 || true
batches=${*:-256 64}
threads=${THREADS:-1}
peer=${MTQ_TORCH_PEER:-$(dirname "$0")/../../shared/peers/sac_torch_update_bench.py}
py=/usr/bin/python3
out=$(mktemp)
for b in $batches; do
  u=300; [ "$b" -le 64 ] && u=600
  for r in $(seq "$rounds"); do
    for t in $threads; do
      env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE $py "$peer" --threads "$t" --batch "$b" --updates "$u" | tee -a "$out"
      "$build/bin/mtq-bench" learner --batch "$b" --hidden 256 --layers 2 --tasks 7 --threads "$t" --updates "$u" --json | tee -a "$out"
    done
  done
done
$py - "$out" <<'PY'
import json, sys, collections
best = collections.defaultdict(float)
for line in open(sys.argv[1]):
    j = json.loads(line)
    key = ("torch" if "peer" in j else "mtq", j["batch"], int(j.get("threads", 1)))
    best[key] = max(best[key], j["updates_per_s"])
for b in sorted({k[1] for k in best}, reverse=True):
    counts = sorted({k[2] for k in best if k[1] == b})
    for t in counts:
        tt, m = best[("torch", b, t)], best[("mtq", b, t)]
        print(f"batch {b}, {t} thread(s): best torch {tt:.1f} updates/s, best mtq {m:.1f} updates/s, "
              f"ratio {m / tt:.2f}")
    if len(counts) > 1:
        m1, mn = best[("mtq", b, counts[0])], best[("mtq", b, counts[-1])]
        tbest = max(best[("torch", b, t)] for t in counts)
        tcount = max(counts, key=lambda t: best[("torch", b, t)])
        print(f"batch {b}: mtq {counts[-1]} threads / {counts[0]}: {mn / m1:.2f}; mtq best "
              f"{max(m1, mn):.1f} / torch at its best ({tcount} threads, {tbest:.1f}): "
              f"{max(m1, mn) / tbest:.2f}")
PY
rm -f "$out"
