#!/usr/bin/env bash
# What each ingredient of the strong pretraining recipe buys: runs variants of
# deploy/configs/pretrain_strong.pbtxt (one field changed each), one after the
# other, and evaluates each final policy with mtq-eval (deterministic, 50
# episodes per task) at Meta-World's random layouts and at the single life's
# novelty (within 0.3 m of the nominal layouts).
#   bench/pretrain_ablations.sh OUT_DIR VARIANT...
# Variants:
#   strong        the preset as it is
#   bc_only       the BC warm start alone (max_updates = bc_warmstart_updates)
#   bc_filtered   bc_weight 0.4 with the Q-filter (the preset's first version)
#   no_warmstart  no BC warm start (RLPD's recipe: demo share + BC term from update 0)
#   no_layernorm  critics without LayerNorm
#   no_bc_term    bc_weight 0 (the demo share and the warm start stay)
#   nominal       demos and training at the fixed training layouts (env.layout NOMINAL)
# Uses $MTQ_BIN (default build/bin): copy the binaries first when building beside it.
# Prints one line per variant and evaluation, and writes OUT_DIR/<variant>/.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BIN="${MTQ_BIN:-$ROOT/build/bin}"
OUT="$1"
shift
mkdir -p "$OUT"
BASE="$ROOT/deploy/configs/pretrain_strong.pbtxt"
domain=70
for v in "$@"; do
  case "$v" in
    strong) expr='' ;;
    bc_only) expr='s/max_updates: 100000/max_updates: 30000/' ;;
    bc_filtered) expr='s/bc_weight: 1.0/bc_weight: 0.4/; s/bc_q_filter: false/bc_q_filter: true/' ;;
    no_warmstart) expr='s/bc_warmstart_updates: 30000/bc_warmstart_updates: 0/' ;;
    no_layernorm) expr='s/critic_layer_norm: true/critic_layer_norm: false/' ;;
    no_bc_term) expr='s/bc_weight: 1.0/bc_weight: 0/' ;;
    nominal) expr='s/layout: METAWORLD/layout: NOMINAL/' ;;
    *) echo "unknown variant $v" >&2; exit 2 ;;
  esac
  domain=$((domain + 1))
  dir="$OUT/$v"
  mkdir -p "$dir"
  sed -e "$expr" -e "s/domain_id: 45/domain_id: $domain/" -e "s/run_id: \"strong\"/run_id: \"abl-$v\"/" \
    "$BASE" > "$dir/config.pbtxt"
  t0=$(date +%s)
  MTQ_BIN="$BIN" "$ROOT/launch/mtq" demo --config "$dir/config.pbtxt" --run-dir "$dir/run" \
    --episodes 3 --timeout 5400 > "$dir/demo.out" 2>&1
  t1=$(date +%s)
  for layout in random novelty; do
    "$BIN/mtq-eval" --checkpoint "$dir/run/prior/checkpoint.bin" --layout "$layout" --episodes 50 \
      --run-dir "$dir/eval-$layout" --log-level warn --json > "$dir/eval-$layout.json"
    python3 - "$v" "$layout" "$((t1 - t0))" "$dir/eval-$layout.json" <<'PY'
import json, sys
v, layout, secs, path = sys.argv[1:]
rows = json.load(open(path))
rows = rows["tasks"] if isinstance(rows, dict) else rows
cells = " ".join("%s %d/%d" % (r["task"], r["successes"], r["episodes"]) for r in rows)
mean = sum(r["successes"] / r["episodes"] for r in rows) / len(rows)
print("%-13s %-8s %5ss  mean %.2f  %s" % (v, layout, secs, mean, cells), flush=True)
PY
  done
done
