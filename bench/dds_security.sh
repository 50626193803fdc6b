#!/usr/bin/env bash
# DDS Security on / off, side by side in one run (issue 22):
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
rmdir "$SEC" && MTQ_BIN="$ROOT/$BUILD/bin" "$ROOT/launch/mtq" security init "$SEC" bench:0 replay:0 >/dev/null
echo "command: bench/dds_security.sh $BUILD $ROUNDS $SECS  (commit $(git -C "$ROOT" rev-parse --short HEAD), CPU: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(grep -q avx512f /proc/cpuinfo && echo AVX-512 || echo 'AVX2, no AVX-512'))"
for r in $(seq "$ROUNDS"); do
  for mode in off on; do
    flags=()
    [ "$mode" = on ] && flags=(--security "$SEC")
    "$BENCH" dds-throughput --persist off --seconds "$SECS" --json "${flags[@]}" | tee -a "$OUT"
    "$BENCH" dds-latency --actors 1,2 --samples 100 --json "${flags[@]}" | tee -a "$OUT"
  done
done
python3 - "$OUT" <<'PYEOF'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.startswith("{")]
def med(pred, key):
    v = [key(r) for r in rows if pred(r)]
    return statistics.median(v) if v else float("nan")
print("| measure | security off (median) | on (median) | on / off |")
print("|---|---|---|---|")
def line(name, pred, key):
    off = med(lambda r: pred(r) and not r["security"], key)
    on = med(lambda r: pred(r) and r["security"], key)
    print("| %s | %.2f | %.2f | %.3f |" % (name, off, on, on / off))
line("transitions/s into mtq-replay", lambda r: r["bench"] == "dds-throughput",
     lambda r: r["transitions_per_s"])
for n in (1, 2):
    lat = lambda r, n=n: r["bench"] == "dds-latency" and r["actors"] == n
    line("policy p50 ms, %d actor(s)" % n, lat, lambda r: r["transport_ms"]["p50"])
    line("policy p99 ms, %d actor(s)" % n, lat, lambda r: r["transport_ms"]["p99"])
PYEOF
