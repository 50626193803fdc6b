#!/bin/bash
# Side by side: PyTorch yardstick vs mtq-bench learner, alternated, N rounds per
# batch size, one thread each; prints one JSON line per run and a summary with
# the best run of each (the most robust figure on a machine shared with others).
#   bench/learner_vs_torch.sh BUILD_DIR [ROUNDS] [BATCHES...]
set -euo pipefail
build=${1:-build}
rounds=${2:-5}
shift 2 || true
batches=${*:-256 64}
peer=${MTQ_TORCH_PEER:-$(dirname "$0")/../../shared/peers/sac_torch_update_bench.py}
py=/usr/bin/python3
out=$(mktemp)
for b in $batches; do
  u=300; [ "$b" -le 64 ] && u=600
  for r in $(seq "$rounds"); do
    env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE $py "$peer" --threads 1 --batch "$b" --updates "$u" | tee -a "$out"
    "$build/bin/mtq-bench" learner --batch "$b" --hidden 256 --layers 2 --tasks 7 --threads 1 --updates "$u" --json | tee -a "$out"
  done
done
$py - "$out" <<'PY'
import json, sys, collections
best = collections.defaultdict(float)
for line in open(sys.argv[1]):
    j = json.loads(line)
    key = ("torch" if "peer" in j else "mtq", j["batch"])
    best[key] = max(best[key], j["updates_per_s"])
for b in sorted({k[1] for k in best}, reverse=True):
    t, m = best[("torch", b)], best[("mtq", b)]
    print(f"batch {b}: best torch {t:.1f} updates/s, best mtq {m:.1f} updates/s, ratio {m / t:.2f}")
PY
rm -f "$out"
