#!/usr/bin/env bash
# Pretraining in bf16 against fp32, side by side, alternated per round: the
# README demo's pretraining (deploy/configs/demo.pbtxt: 25,000 updates of the
# behaviour-cloning warm start at batch 256 over DDS) with learner.gemm
# onednn-bf16 against eigen, then each prior evaluated over EPISODES random
# layouts a task (deterministic):
#
#   bench/bf16_pretrain.sh [ROUNDS=1] [EPISODES=10]
#
# Per demo a JSON line (precision, pretraining seconds, the learner's
# updates/s, mean success and per task); then the ratios bf16 / fp32 of the
# medians. Run folders under runs/bench-bf16-pretrain-PID (--insecure: the
# security cost is another bench's).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
ROUNDS="${1:-1}"
EPISODES="${2:-10}"
WORK="$ROOT/runs/bench-bf16-pretrain-$$"
mkdir -p "$WORK"
OUT="$WORK/results.jsonl"
# The demo's learner.gemm (bf16-where-available) replaced by each precision's.
sed 's/^  gemm: .*/  gemm: "eigen"/' "$ROOT/deploy/configs/demo.pbtxt" > "$WORK/fp32.pbtxt"
sed 's/^  gemm: .*/  gemm: "onednn-bf16"/' "$ROOT/deploy/configs/demo.pbtxt" > "$WORK/bf16.pbtxt"
grep -q 'gemm: "eigen"' "$WORK/fp32.pbtxt" || { echo "bf16_pretrain: no learner.gemm line to set in demo.pbtxt" >&2; exit 2; }
echo "command: bench/bf16_pretrain.sh $ROUNDS $EPISODES  (commit $(git -C "$ROOT" rev-parse --short HEAD), CPU: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(grep -q avx512_bf16 /proc/cpuinfo && echo 'AVX-512 with AVX512_BF16' || echo 'no AVX512_BF16'), load average $(cut -d' ' -f1 /proc/loadavg))"
for r in $(seq "$ROUNDS"); do
  for p in fp32 bf16; do
    run="$WORK/run-$p-$r"
    MTQ_NO_CURRENT_LINK=1 "$ROOT/launch/mtq" demo --config "$WORK/$p.pbtxt" --run-dir "$run" \
      --life-steps 0 --episodes "$EPISODES" --insecure > "$run.out" 2>&1
    python3 - "$run" "$p" "$r" <<'EOF' | tee -a "$OUT"
import json, re, sys
run, precision, rnd = sys.argv[1], sys.argv[2], int(sys.argv[3])
out = open(run + ".out").read()
pre = int(re.search(r"pretraining done in (\d+) s", out).group(1))
tasks = {m.group(1): [int(m.group(2)), int(m.group(3))]
         for m in re.finditer(r"^(\S+)\s+(\d+)/(\d+)\s", open(run + "/eval.txt").read(), re.M)}
rates = [json.loads(l).get("updates_per_s", 0) for l in open(run + "/metrics/learner-0.jsonl")]
gemm = re.search(r"gemm: (\S+)", open(run + "/logs/learner-0.log").read()).group(1)
print(json.dumps({"precision": precision, "round": rnd, "gemm": gemm, "pretrain_s": pre,
                  "updates_per_s_median": sorted(rates)[len(rates) // 2],
                  "success": sum(k for k, _ in tasks.values()) / sum(n for _, n in tasks.values()),
                  "tasks": tasks}))
EOF
  done
done
python3 - "$OUT" <<'EOF'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
for key in ("pretrain_s", "updates_per_s_median", "success"):
    med = {p: statistics.median(r[key] for r in rows if r["precision"] == p) for p in ("fp32", "bf16")}
    print("%-22s fp32 %8.2f  bf16 %8.2f  bf16 / fp32 %.3f" % (key, med["fp32"], med["bf16"],
                                                              med["bf16"] / med["fp32"]))
EOF
