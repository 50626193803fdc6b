#!/usr/bin/env bash
# The README demo's cluster with DDS Security on (the default: the run's own
# CA) against off (--insecure), side by side, alternated per round:
#
#   bench/demo_security.sh [ROUNDS=2] [LIFE_STEPS=0]
#
# Each demo runs to its end (pretraining over DDS, the prior export, the
# evaluation, and LIFE_STEPS-step single lives: in-process, no DDS, so 0 by
# default); per demo a JSON line with its pretraining and total seconds, then
# the ratios on / off of the medians. Run folders under runs/bench-demo-security-PID.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
ROUNDS="${1:-2}"
LIFE_STEPS="${2:-0}"
WORK="$ROOT/runs/bench-demo-security-$$"
mkdir -p "$WORK"
OUT="$WORK/results.jsonl"
echo "command: bench/demo_security.sh $ROUNDS $LIFE_STEPS  (commit $(git -C "$ROOT" rev-parse --short HEAD), CPU: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(grep -q avx512f /proc/cpuinfo && echo AVX-512 || echo 'AVX2, no AVX-512'), load average $(cut -d' ' -f1 /proc/loadavg))"
for r in $(seq "$ROUNDS"); do
  for mode in off on; do
    flags=()
    [ "$mode" = off ] && flags=(--insecure)
    run="$WORK/run-$mode-$r"
    t0=$(date +%s.%N)
    MTQ_NO_CURRENT_LINK=1 "$ROOT/launch/mtq" demo --run-dir "$run" --life-steps "$LIFE_STEPS" \
      "${flags[@]}" > "$run.out" 2>&1
    t1=$(date +%s.%N)
    pre=$(sed -n 's/^mtq: pretraining done in \([0-9]*\) s.*/\1/p' "$run.out")
    echo "{\"mode\": \"$mode\", \"round\": $r, \"pretrain_s\": $pre, \"total_s\": $(echo "$t1 - $t0" | bc), \"load\": $(cut -d' ' -f1 /proc/loadavg)}" | tee -a "$OUT"
  done
done
python3 - "$OUT" <<'EOF'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
for key in ("pretrain_s", "total_s"):
    med = {m: statistics.median(r[key] for r in rows if r["mode"] == m) for m in ("off", "on")}
    print("%-10s off %7.1f  on %7.1f  on / off %.3f" % (key, med["off"], med["on"], med["on"] / med["off"]))
EOF
