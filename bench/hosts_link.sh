#!/usr/bin/env bash
# Across a host link / within one host, side by side in one run.
# Needs root (network namespaces, tests/network/hosts.sh).
#
#   bench/hosts_link.sh [BUILD_DIR=build] [ROUNDS=2] [SECONDS=8]
#
# Two test hosts a and b (own network stacks and /dev/shm, one bridge).
# The benches run on a; alternately their children (the replay server, the
# policy sinks) run on a too, or on b:
#   mtq-bench dds-throughput --persist off --seconds SECONDS --json [--spawn-prefix "hosts.sh exec N b"]
#   mtq-bench dds-latency --actors 1,2 --samples 100 --json [--spawn-prefix ...]
# and prints every JSON line and the ratios across / within of the medians.
# Delay and loss on the link (tc netem) need the kernel's sch_netem, which
# this machine's kernel lacks: the script says so and measures without it.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${1:-build}"
ROUNDS="${2:-2}"
SECS="${3:-8}"
BENCH="$ROOT/$BUILD/bin/mtq-bench"
HOSTS="$ROOT/tests/network/hosts.sh"
NAME="mtqbl$$"
OUT="$(mktemp /tmp/mtq-hosts-link.XXXXXX.jsonl)"
trap '"$HOSTS" down "$NAME"; rm -f "$OUT"' EXIT
"$HOSTS" up "$NAME" 2
echo "command: bench/hosts_link.sh $BUILD $ROUNDS $SECS  (commit $(git -C "$ROOT" rev-parse --short HEAD), CPU: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(grep -q avx512f /proc/cpuinfo && echo AVX-512 || echo 'AVX2, no AVX-512'))"
if tc qdisc add dev "$NAME-b" root netem delay 20ms loss 1% 2>/dev/null; then
  tc qdisc del dev "$NAME-b" root
  echo "netem: available (not used by this script yet)"
else
  echo "netem: not available on this kernel (sch_netem): no delay/loss runs"
fi
for r in $(seq "$ROUNDS"); do
  for where in within across; do
    prefix=()
    [ "$where" = across ] && prefix=(--spawn-prefix "$HOSTS exec $NAME b")
    for b in "dds-throughput --persist off --seconds $SECS" "dds-latency --actors 1,2 --samples 100"; do
      # shellcheck disable=SC2086
      "$HOSTS" exec "$NAME" a "$BENCH" $b --json "${prefix[@]}" | sed "s/^{/{\"mode\": \"$where\", /" | tee -a "$OUT"
    done
  done
done
python3 "$ROOT/bench/transport_ratios.py" "$OUT" within across "within host a" "a -> b across the link"
