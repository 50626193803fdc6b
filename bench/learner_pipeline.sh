#!/usr/bin/env bash
# Learner updates/s inside the pipeline / standalone `mtq-bench learner`, same session.
#
#   bench/learner_pipeline.sh [BUILD_DIR=build-bench] [ROUNDS=3] [UPDATES=1500]
#
# Alternates, ROUNDS times:
#   standalone: mtq-bench learner --batch 256 --hidden 256 --layers 2 --tasks 7 --threads 1 --updates 1000 --json
#   pipeline:   mtq-replay (prior_dataset deploy/prior/prior.mtqd) + mtq-learner with
#               learner.sample_table "prior" (batches over DDS sample request/reply,
#               prefetch 4, policy published every 50 updates; no actors, so the two
#               cores are not shared with physics), max_updates UPDATES; the rate is
#               total updates / total time, i.e.
#               updates / sum(100 / updates_per_s) over the learner's metrics records
#               (<run>/metrics/learner-0.jsonl, one per 100 updates), the first
#               record (startup, discovery) excluded.
# Prints one JSON line per measurement and a summary: ratio of medians and of bests.
# LEARNER_THREADS=2 runs both at learner.threads 2 (mtq-bench --threads 2);
# PUBLISH_EVERY=N sets the pipeline learner's publish_every_updates (50).
# REPLAY_PREFIX / LEARNER_PREFIX go before the two processes' command lines:
# test hosts' namespaces ("tests/network/hosts.sh exec NAME b", which execs in
# place), for the learner across a host link (docs/performance.md).
#
# OBSERVERS=1 instead alternates three pipelines per round and sets the last
# two against the first: plain; dds.statistics on (Fast DDS's statistics
# writers in both processes); the dashboard attached (`launch/mtq monitor`
# in a detached tmux, redrawing twice a second).
# SECURITY=1 instead alternates two pipelines per round: plain, and the same
# with dds.security on (a throw-away `launch/mtq security init` folder with
# the replay-0 and learner-0 identities: every batch and policy encrypted).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${1:-build-bench}"
ROUNDS="${2:-3}"
UPDATES="${3:-1500}"
BIN="$ROOT/$BUILD/bin"
DOMAIN=$((120 + $$ % 30))
WORK="$ROOT/runs/bench-pipeline-$$"
mkdir -p "$WORK"
PIDS=()
cleanup() {
  for p in "${PIDS[@]:-}"; do [ -n "$p" ] && kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT

standalone() {
  "$BIN/mtq-bench" learner --batch 256 --hidden 256 --layers 2 --tasks 7 --threads "${LEARNER_THREADS:-1}" --updates 1000 --json |
    python3 -c 'import json,sys; d=json.loads(sys.stdin.read()); print("%.2f" % d["updates_per_s"])'
}

pipeline() {
  local variant="${2:-plain}"
  local run="$WORK/run-$1-$variant"
  local stats=""
  [ "$variant" = statistics ] && stats="statistics: true"
  [ "$variant" = secured ] && stats="security { enabled: true dir: \"$WORK/security\" }"
  rm -rf "$run"; mkdir -p "$run"
  cat > "$run/config.pbtxt" <<EOF
run_id: "bench-pipeline"
seed: 1
dds { domain_id: $DOMAIN $stats }
cluster {
  process { role: "replay" id: 0 }
  process { role: "learner" id: 0 }
}
sac { batch_size: 256 hidden: 256 layers: 2 num_tasks: 7 }
replay { prior_dataset: "deploy/prior/prior.mtqd" persist: false samples_per_insert: 0 }
learner {
  sample_table: "prior"
  threads: ${LEARNER_THREADS:-1}
  max_updates: $UPDATES
  checkpoint_every_updates: 1000000
  checkpoint_every_seconds: 3600
  prefetch_batches: 4
  publish_every_updates: ${PUBLISH_EVERY:-50}
}
EOF
  # shellcheck disable=SC2086
  ${REPLAY_PREFIX:-} "$BIN/mtq-replay" --config "$run/config.pbtxt" --run-dir "$run" --id 0 > "$run/replay.log" 2>&1 &
  local rp=$!
  # shellcheck disable=SC2086
  ${LEARNER_PREFIX:-} "$BIN/mtq-learner" --config "$run/config.pbtxt" --run-dir "$run" --id 0 > "$run/learner.log" 2>&1 &
  local lp=$!
  PIDS=("$rp" "$lp")
  local session="mtq-bench-monitor-$$"
  if [ "$variant" = monitor ]; then
    tmux new-session -d -s "$session" -x 160 -y 50 \
      "MTQ_BIN=$BIN $ROOT/launch/mtq monitor --config $run/config.pbtxt --run-dir $run"
  fi
  local m="$run/metrics/learner-0.jsonl"
  # Done when the learner logs max_updates (it then idles until stopped).
  for _ in $(seq 1 1200); do
    if grep -q "reached max_updates" "$run/learner.log" 2>/dev/null; then break; fi
    if ! kill -0 "$lp" 2>/dev/null || ! kill -0 "$rp" 2>/dev/null; then
      echo "pipeline: a process died; logs in $run" >&2; exit 1
    fi
    sleep 0.25
  done
  if [ "$variant" = monitor ]; then tmux kill-session -t "$session" 2>/dev/null || true; fi
  kill "$lp" "$rp"; wait "$lp" "$rp" 2>/dev/null || true
  PIDS=()
  python3 "$ROOT/bench/learner_rate.py" "$m"
}

VARIANTS=()
[ "${OBSERVERS:-0}" = 1 ] && VARIANTS=(plain statistics monitor)
if [ "${SECURITY:-0}" = 1 ]; then
  VARIANTS=(plain secured)
  MTQ_BIN="$BIN" "$ROOT/launch/mtq" security init "$WORK/security" replay:0 learner:0 >/dev/null
fi
if [ "${#VARIANTS[@]}" -gt 0 ]; then
  RATES=()  # per variant: its rate in every round
  for r in $(seq 1 "$ROUNDS"); do
    line="{\"round\": $r"
    for i in "${!VARIANTS[@]}"; do
      read -r rate _ _ <<< "$(pipeline "$r" "${VARIANTS[$i]}")"
      RATES[$i]="${RATES[$i]:-} $rate"
      line="$line, \"${VARIANTS[$i]}\": $rate"
    done
    echo "$line}"
  done
  python3 - "${VARIANTS[@]}" -- "${RATES[@]}" <<'EOF'
import statistics, sys
cut = sys.argv.index("--")
names, rates = sys.argv[1:cut], [[float(x) for x in r.split()] for r in sys.argv[cut + 1:]]
a = rates[0]
for name, xs in zip(names[1:], rates[1:]):
    print("%s / plain: median %.3f (%.1f / %.1f updates/s), best %.3f, per round %s" % (
        name, statistics.median(xs) / statistics.median(a), statistics.median(xs),
        statistics.median(a), max(xs) / max(a), ["%.3f" % (y / x) for x, y in zip(a, xs)]))
EOF
  rm -rf "$WORK"
  exit 0
fi

S=(); P=()
for r in $(seq 1 "$ROUNDS"); do
  s=$(standalone)
  read -r p waits n <<< "$(pipeline "$r")"
  S+=("$s"); P+=("$p")
  echo "{\"round\": $r, \"standalone_updates_per_s\": $s, \"pipeline_updates_per_s\": $p, \"pipeline_updates\": $n, \"pipeline_sample_waits\": $waits}"
done
python3 - "${S[*]}" "${P[*]}" <<'EOF'
import statistics, sys
s = [float(x) for x in sys.argv[1].split()]
p = [float(x) for x in sys.argv[2].split()]
ms, mp = statistics.median(s), statistics.median(p)
print("standalone updates/s: median %.1f, best %.1f, all %s" % (ms, max(s), s))
print("pipeline   updates/s: median %.1f, best %.1f, all %s" % (mp, max(p), p))
print("ratio (median/median): %.3f   ratio (best/best): %.3f   per-round: %s" % (
    mp / ms, max(p) / max(s), ["%.3f" % (b / a) for a, b in zip(s, p)]))
EOF
rm -rf "$WORK"
