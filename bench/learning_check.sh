#!/usr/bin/env bash
# Issue 5's learning check: MT-SAC through the DDS pipeline on reach and
# drawer-close (deploy/configs/learning_check.pbtxt), then every kept
# checkpoint (the last five, 10,000 updates apart) evaluated for 10 episodes
# per task with deterministic and with sampled actions.
#   bench/learning_check.sh [RUN_DIR] [SEED]
# At the fixed training layout a deterministic policy repeats one rollout, so
# one checkpoint's 10/10 or 0/10 is one sample: the five checkpoints and the
# sampled actions are what show whether the skill is learned or a lucky snapshot.
set -euo pipefail
cd "$(dirname "$0")/.."
RUN=${1:-runs/learning-check}
SEED=${2:-2}
CFG=$(mktemp --suffix .pbtxt)
sed "s/^seed: .*/seed: $SEED/" deploy/configs/learning_check.pbtxt > "$CFG"
echo "command: bench/learning_check.sh $RUN $SEED (commit $(git rev-parse --short HEAD))"
start=$(date +%s)
./launch/mtq demo --config "$CFG" --run-dir "$RUN" --episodes 10 --timeout 5400 > "$RUN.out" 2>&1 || {
  tail -n 20 "$RUN.out"; exit 1; }
echo "pretraining + export: $(( $(date +%s) - start )) s wall"
for mode in deterministic stochastic; do
  flag=""; [ $mode = stochastic ] && flag="--stochastic"
  declare -A ok=() n=()
  for c in "$RUN"/checkpoints/ckpt-*.bin; do
    line=$(build/bin/mtq-eval --config "$RUN/config.pbtxt" --run-dir "$RUN/tmp" --checkpoint "$c" \
             --episodes 10 --log-level warn $flag --json)
    for t in reach drawer-close; do
      s=$(python3 -c "import json,sys; r=[x for x in json.loads(sys.argv[1]) if x['task']==sys.argv[2]][0]; print(r['successes'])" "$line" "$t")
      ok[$t]=$(( ${ok[$t]:-0} + s )); n[$t]=$(( ${n[$t]:-0} + 10 ))
      printf "%-12s %s %-14s %2d/10\n" "$mode" "$(basename "$c" .bin)" "$t" "$s"
    done
  done
  for t in reach drawer-close; do
    printf "%-12s all kept checkpoints %-14s %d/%d (%.0f%%)\n" "$mode" "$t" "${ok[$t]}" "${n[$t]}" \
      "$(python3 -c "print(100*${ok[$t]}/${n[$t]})")"
  done
  unset ok n
done
rm -f "$CFG"
