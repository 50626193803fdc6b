#!/bin/bash
# A/B of the learning core between two builds (e.g. a compiler flag on and off):
# alternates `mtq-bench learner` of BUILD_A and BUILD_B, ROUNDS rounds per
# batch size, and prints per build and batch the wall-clock best and the
# range and median of updates per CPU-second (the steadier figure on a shared
# machine). Usage: bench/learner_ab.sh BUILD_A BUILD_B [ROUNDS]
set -euo pipefail
a=${1:?BUILD_A}; b=${2:?BUILD_B}; rounds=${3:-5}
out=$(mktemp)
for batch in 64 256; do
  updates=$([ "$batch" = 64 ] && echo 600 || echo 300)
  for _ in $(seq "$rounds"); do
    for build in "$a" "$b"; do
      echo "$batch $build $("$build/bin/mtq-bench" learner --batch "$batch" --hidden 256 --layers 2 \
        --tasks 7 --threads 1 --updates "$updates" --json 2>/dev/null | tail -1)" >> "$out"
    done
  done
done
python3 - "$out" <<'PY'
import collections, json, sys
runs = collections.defaultdict(list)
for line in open(sys.argv[1]):
    batch, build, js = line.split(" ", 2)
    j = json.loads(js)
    runs[(int(batch), build)].append((j["updates_per_s"], j["updates"] / j["cpu_seconds"]))
for (batch, build), v in sorted(runs.items()):
    cpu = sorted(y for _, y in v)
    print("batch %4d  %-30s wall best %7.1f  per CPU-s %.0f-%.0f (median %.0f)" % (
        batch, build, max(x for x, _ in v), cpu[0], cpu[-1], cpu[len(cpu) // 2]))
PY
rm -f "$out"
