#!/bin/bash
# Single lives of the seven tasks under each novelty of tasks/novelty.h, one
# run folder per novelty (resumable: a rerun skips the lives already done),
# then one table and figure across them in RUNROOT/report (report.py --novelties).
#   bench/novelty_lives.sh RUNROOT [NOVELTY ...]
# Defaults: 10 trials, 5,000-step lives, goal visible, the three methods,
# the shipped prior; MTQ_BIN picks the binaries (a copy, while you rebuild).
set -euo pipefail
root=${1:?usage: bench/novelty_lives.sh RUNROOT [NOVELTY ...]}
shift
novelties=("$@")
[ ${#novelties[@]} -gt 0 ] || novelties=(layout gravity-0.5 gravity-1.5 wind friction-0.3 mass-3
                                          layout+friction-0.3 layout+mass-3)
here=$(cd "$(dirname "$0")/.." && pwd)
trials=${TRIALS:-10} steps=${MAX_STEPS:-5000}
mkdir -p "$root"
for n in "${novelties[@]}"; do
  echo "== $n ($(date -u +%H:%M:%S))"
  "$here/launch/mtq" single-life "$here/deploy/configs/single_life.pbtxt" \
    --run-dir "$root/$n" --masking off --trials "$trials" --max-steps "$steps" \
    --methods mt-qwale,mt-sac-finetune,mt-sac-frozen --novelty "$n" --no-report \
    --log-level warn
done
/usr/bin/python3 "$here/launch/report.py" --novelties "$root/report" "$root"/*/
echo "commit $(git -C "$here" rev-parse --short HEAD), CPU: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2), \
$(grep -q avx512f /proc/cpuinfo && echo AVX-512 || echo AVX2 only)"
