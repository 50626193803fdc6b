#!/usr/bin/env bash
# Lives per hour on one host: the same lockstep lives with --jobs 1 and with
# --jobs J (one process per core), alternated ROUNDS times, side by side as a
# ratio. Each life is a goal-hidden fine-tune life of STEPS steps (the frozen
# prior fails those, so every life runs its full length and learns from step
# 1,000): the work a hard life does, shorter.
#   bench/lives_jobs.sh [ROUNDS=2] [J=2] [LIVES=4] [STEPS=3000]
set -euo pipefail
rounds=${1:-2} jobs=${2:-2} lives=${3:-4} steps=${4:-3000}
here="$(cd "$(dirname "$0")/.." && pwd)"
tmp="$(mktemp -d /tmp/mtq-lives-jobs.XXXXXX)"
trap 'rm -rf "$tmp"' EXIT
one() {  # $1 = jobs; prints the seconds the lives took
  local run="$tmp/run-$1-$RANDOM" t0
  t0=$(date +%s.%N)
  "$here/launch/mtq" single-life "$here/deploy/configs/hard_lives.pbtxt" --run-dir "$run" \
    --tasks push --trials "$lives" --max-steps "$steps" --methods mt-sac-finetune \
    --masking on --jobs "$1" --no-report --log-level warn >/dev/null
  python3 -c "print($(date +%s.%N) - $t0)"
}
echo "lives_jobs: $lives lives of $steps steps, --jobs 1 against --jobs $jobs, $rounds rounds"
echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores," \
     "$(grep -q avx512f /proc/cpuinfo && echo AVX-512 || echo AVX2)"
for r in $(seq 1 "$rounds"); do
  a=$(one 1); b=$(one "$jobs")
  printf 'round %d: --jobs 1 %.1f s, --jobs %d %.1f s, lives/hour ratio %.2f\n' \
    "$r" "$a" "$jobs" "$b" "$(python3 -c "print($a / $b)")"
done
