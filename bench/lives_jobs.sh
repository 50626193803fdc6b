#!/usr/bin/env bash
# Lockstep lives per hour on one host, side by side in one run: the same
# lives with --jobs 1 (one process, one thread), --jobs J (one process per
# core) and --jobs 1 with single_life.threads 2 (one life on two cores: the
# two-lane update), alternated ROUNDS times, as ratios to the first. Each
# life is a goal-hidden fine-tune life of STEPS steps (the frozen prior fails
# those, so every life runs its full length and learns from step 1,000): the
# work of a hard life, shorter.
#   bench/lives_jobs.sh [ROUNDS=2] [J=2] [LIVES=4] [STEPS=3000]
set -euo pipefail
rounds=${1:-2} jobs=${2:-2} lives=${3:-4} steps=${4:-3000}
here="$(cd "$(dirname "$0")/.." && pwd)"
tmp="$(mktemp -d /tmp/mtq-lives-jobs.XXXXXX)"
trap 'rm -rf "$tmp"' EXIT
config="$here/deploy/configs/hard_lives.pbtxt"
sed 's/^single_life {$/single_life {\n  threads: 2/' "$config" > "$tmp/threads2.pbtxt"
grep -q "threads: 2" "$tmp/threads2.pbtxt" || { echo "lives_jobs: no single_life section in $config" >&2; exit 1; }
one() {  # $1 = config, $2 = jobs; prints the seconds the lives took
  local run="$tmp/run-$RANDOM$RANDOM" t0
  t0=$(date +%s.%N)
  "$here/launch/mtq" single-life "$1" --run-dir "$run" --tasks push --trials "$lives" \
    --max-steps "$steps" --methods mt-sac-finetune --masking on --jobs "$2" --no-report \
    --log-level warn >/dev/null
  python3 -c "print($(date +%s.%N) - $t0)"
}
echo "lives_jobs: $lives lives of $steps steps; --jobs 1, --jobs $jobs, --jobs 1 threads 2; $rounds rounds"
echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores," \
     "$(grep -q avx512f /proc/cpuinfo && echo AVX-512 || echo AVX2), commit $(git -C "$here" rev-parse --short HEAD)"
for r in $(seq 1 "$rounds"); do
  a=$(one "$config" 1); b=$(one "$config" "$jobs"); c=$(one "$tmp/threads2.pbtxt" 1)
  python3 - "$r" "$a" "$b" "$c" "$jobs" "$lives" "$steps" <<'PY'
import sys
r, a, b, c, j, n, s = sys.argv[1], *map(float, sys.argv[2:5]), sys.argv[5], int(sys.argv[6]), int(sys.argv[7])
print("round %s: --jobs 1 %.1f s (%.0f life steps/s), --jobs %s %.1f s (%.2fx the lives/hour), "
      "threads 2 %.1f s (%.2fx)" % (r, a, n * s / a, j, b, a / b, c, a / c))
PY
done
