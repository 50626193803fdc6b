#!/usr/bin/env bash
# DDS Security on / off, side by side in one run:
#
#   bench/dds_security.sh [BUILD_DIR=build] [ROUNDS=3] [SECONDS=8]
#
# Makes a throw-away security folder (launch/mtq security init with the
# bench-0 and replay-0 identities), then alternates off/on ROUNDS times:
#   mtq-bench dds-throughput --persist off --seconds SECONDS --json [--security DIR]
#     (transitions/s from one transitions_writer into a real mtq-replay)
#   mtq-bench dds-latency --actors 1,2 --samples 100 --json [--security DIR]
#     (policy broadcast of the real 256x2 actor weights, p50/p99 to N sinks)
# and prints every JSON line and the ratios on/off of the medians.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${1:-build}"
ROUNDS="${2:-3}"
SECS="${3:-8}"
BENCH="$ROOT/$BUILD/bin/mtq-bench"
SEC="$(mktemp -d /tmp/mtq-bench-security.XXXXXX)"
OUT="$SEC/results.jsonl"
trap 'rm -rf "$SEC"' EXIT
rmdir "$SEC" && MTQ_BIN="$ROOT/$BUILD/bin" "$ROOT/launch/mtq" security init "$SEC" --bench bench:0 replay:0 >/dev/null
echo "command: bench/dds_security.sh $BUILD $ROUNDS $SECS  (commit $(git -C "$ROOT" rev-parse --short HEAD), CPU: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(grep -q avx512f /proc/cpuinfo && echo AVX-512 || echo 'AVX2, no AVX-512'))"
for r in $(seq "$ROUNDS"); do
  for mode in off on; do
    flags=()
    [ "$mode" = on ] && flags=(--security "$SEC")
    for b in "dds-throughput --persist off --seconds $SECS" "dds-latency --actors 1,2 --samples 100"; do
      # shellcheck disable=SC2086
      "$BENCH" $b --json "${flags[@]}" | sed "s/^{/{\"mode\": \"$mode\", /" | tee -a "$OUT"
    done
  done
done
python3 "$ROOT/bench/transport_ratios.py" "$OUT" off on "security off" "on"
