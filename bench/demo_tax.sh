#!/usr/bin/env bash
# The learner's updates/s inside the README demo cluster (replay, learner, two
# actors over DDS on this host: deploy/configs/demo.pbtxt, a behaviour-cloning
# warm start, so the actors spend it held back by the replay's rate limiter)
# against standalone `mtq-bench learner` at the same batch, same session,
# alternated; with each DDS profiles file given, one cluster per file.
#
#   bench/demo_tax.sh [BUILD_DIR=build] [ROUNDS=3] [UPDATES=3000] [PROFILES ...]
#
# PROFILES default to deploy/dds_profiles.xml. Per cluster it prints the
# learner's rate (bench/learner_rate.py) and each process's CPU seconds over the run (utime +
# stime from /proc, user and kernel apart), then ratios of medians and bests.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${1:-build}"
ROUNDS="${2:-3}"
UPDATES="${3:-3000}"
shift 3 2>/dev/null || shift $#
PROFILES=("$@")
[ ${#PROFILES[@]} -gt 0 ] || PROFILES=("$ROOT/deploy/dds_profiles.xml")
BIN="$ROOT/$BUILD/bin"
WORK="$ROOT/runs/bench-demo-tax-$$"
mkdir -p "$WORK"
cleanup() {
  for r in "$WORK"/run-*; do [ -f "$r/cluster.json" ] && MTQ_BIN="$BIN" "$ROOT/launch/mtq" down --run-dir "$r" >/dev/null 2>&1 || true; done
}
trap cleanup EXIT

standalone() {
  "$BIN/mtq-bench" learner --batch 256 --hidden 256 --layers 2 --tasks 7 --threads 1 --updates 1000 --json |
    python3 -c 'import json,sys; d=json.loads(sys.stdin.read()); print("%.2f" % d["updates_per_s"])'
}

# The demo table is recorded once and copied into every run folder.
DEMOS="$WORK/demos.mtqd"

cluster() {  # round, profiles index
  local run="$WORK/run-$1-$2" profiles="${PROFILES[$2]}"
  rm -rf "$run"; mkdir -p "$run"
  sed -e "s|dds { domain_id: 42 }|dds { domain_id: $((130 + $$ % 20)) profiles_file: \"$profiles\" }|" \
      -e "s|max_updates: 25000|max_updates: $UPDATES|" \
      -e 's|^  gemm: .*|  gemm: "eigen"|' "$ROOT/deploy/configs/demo.pbtxt" > "$WORK/demo-$2.pbtxt"  # as the standalone bench
  [ -f "$DEMOS" ] && cp "$DEMOS" "$run/demos.mtqd"
  MTQ_BIN="$BIN" "$ROOT/launch/mtq" up "$WORK/demo-$2.pbtxt" --run-dir "$run" --detach --log-level warn >/dev/null
  [ -f "$DEMOS" ] || cp "$run/demos.mtqd" "$DEMOS"
  local m="$run/metrics/learner-0.jsonl"
  for _ in $(seq 1 2400); do  # done at the metrics record of the last update
    [ -f "$m" ] && [ "$(tail -n 1 "$m" | python3 -c 'import json,sys; print(json.loads(sys.stdin.read() or "{}").get("update_step", 0))' 2>/dev/null || echo 0)" -ge "$UPDATES" ] && break
    sleep 0.25
  done
  local rate
  read -r rate _ _ <<< "$(python3 "$ROOT/bench/learner_rate.py" "$m")"
  python3 - "$run" "$rate" <<'PY'
import json, os, sys
run, rate = sys.argv[1], float(sys.argv[2])
state = json.load(open(os.path.join(run, "cluster.json")))
tick = os.sysconf("SC_CLK_TCK")
cpu = {}
for p in state["processes"]:
    f = open("/proc/%d/stat" % p["pid"]).read().rsplit(")", 1)[1].split()
    cpu["%s:%d" % (p["role"], p["id"])] = (int(f[11]) / tick, int(f[12]) / tick)
print(json.dumps({"rate": round(rate, 2), "cpu_user_kernel_s": cpu}))
PY
  MTQ_BIN="$BIN" "$ROOT/launch/mtq" down --run-dir "$run" >/dev/null
}

declare -A C
S=()
for r in $(seq 1 "$ROUNDS"); do
  s=$(standalone); S+=("$s")
  for i in "${!PROFILES[@]}"; do
    out=$(cluster "$r" "$i")
    C[$i]="${C[$i]:-} $(python3 -c 'import json,sys; print(json.loads(sys.argv[1])["rate"])' "$out")"
    echo "{\"round\": $r, \"standalone_updates_per_s\": $s, \"profiles\": \"${PROFILES[$i]}\", \"cluster\": $out}"
  done
done
for i in "${!PROFILES[@]}"; do
  python3 - "${S[*]}" "${C[$i]}" "${PROFILES[$i]}" <<'PY'
import statistics, sys
s = [float(x) for x in sys.argv[1].split()]
c = [float(x) for x in sys.argv[2].split()]
print("%s: demo cluster / standalone: median %.3f (%.1f / %.1f updates/s), best %.3f" % (
    sys.argv[3], statistics.median(c) / statistics.median(s), statistics.median(c),
    statistics.median(s), max(c) / max(s)))
PY
done
echo "commit $(git -C "$ROOT" rev-parse --short HEAD), CPU:$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2), \
$(grep -q avx512f /proc/cpuinfo && echo AVX-512 || echo AVX2 only); command: bench/demo_tax.sh $BUILD $ROUNDS $UPDATES ${PROFILES[*]}"
