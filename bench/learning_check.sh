#!/usr/bin/env bash
# The learning check: MT-SAC through the DDS pipeline on reach and
# drawer-close (deploy/configs/learning_check.pbtxt, or CONFIG's env.tasks),
# then every kept checkpoint (the last five, 10,000 updates apart) evaluated
# for 10 episodes per task with deterministic and with sampled actions.
#   bench/learning_check.sh [RUN_DIR] [SEED] [CONFIG]
#   GEMM=onednn-bf16 bench/learning_check.sh ...   the learner's products in bf16 (learner.gemm)
# At the fixed training layout a deterministic policy repeats one rollout, so
# one checkpoint's 10/10 or 0/10 is one sample: the five checkpoints and the
# sampled actions are what show whether the skill is learned or a lucky snapshot.
set -euo pipefail
cd "$(dirname "$0")/.."
RUN=${1:-runs/learning-check}
SEED=${2:-2}
BASE=${3:-deploy/configs/learning_check.pbtxt}
BIN=${MTQ_BIN:-build/bin}  # as in launch/mtq: binaries copied aside keep a long run safe from rebuilds
CFG=$(mktemp --suffix .pbtxt)
trap 'rm -f "$CFG"' EXIT
grep -q '^seed:' "$BASE" || { echo "$BASE has no top-level seed: line to set" >&2; exit 2; }
sed "s/^seed: .*/seed: $SEED/" "$BASE" > "$CFG"
if [ -n "${GEMM:-}" ]; then sed -i "s/^learner {/learner { gemm: \"$GEMM\"/" "$CFG"; fi
echo "command: ${GEMM:+GEMM=$GEMM }bench/learning_check.sh $RUN $SEED $BASE (commit $(git rev-parse --short HEAD))"
start=$(date +%s)
./launch/mtq demo --config "$CFG" --run-dir "$RUN" --episodes 10 --timeout 5400 --life-steps 0 > "$RUN.out" 2>&1 || {
  tail -n 20 "$RUN.out"; exit 1; }
echo "pretraining + export: $(( $(date +%s) - start )) s wall"
# One line per mode, checkpoint and task ("<mode> <ckpt> <task> k/10"), then
# the totals per mode and task; all of it also in $RUN/learning_check.txt.
OUT="$RUN/learning_check.txt"
: > "$OUT"
for mode in deterministic stochastic; do
  flag=""; [ $mode = stochastic ] && flag="--stochastic"
  for c in "$RUN"/checkpoints/ckpt-*.bin; do
    json=$("$BIN"/mtq-eval --config "$RUN/config.pbtxt" --run-dir "$RUN/tmp" --checkpoint "$c" \
             --episodes 10 --log-level warn $flag --json)
    python3 -c 'import json,sys
for r in json.loads(sys.argv[3]):
    print("%-12s %s %-20s %2d/10" % (sys.argv[1], sys.argv[2], r["task"], r["successes"]))' \
      "$mode" "$(basename "$c" .bin)" "$json" >> "$OUT"
  done
done
totals=$(python3 - "$OUT" <<'PY'
import collections, sys
ok, n = collections.Counter(), collections.Counter()
for line in open(sys.argv[1]):
    mode, _, task, frac = line.split()
    k, m = frac.split("/")
    ok[mode, task] += int(k)
    n[mode, task] += int(m)
for mode, task in ok:
    print("%-12s all kept checkpoints %-20s %d/%d (%.0f%%)" % (
        mode, task, ok[mode, task], n[mode, task], 100.0 * ok[mode, task] / n[mode, task]))
PY
)
echo "$totals" >> "$OUT"
cat "$OUT"
