#!/bin/bash
# bf16 against fp32, side by side in one run (docs/performance.md#bf16):
#  - a life: mtq-single-life on the strong prior's first pick-place hard life
#    (a layout neither learner solves early, so every run takes all its
#    steps), STEPS steps, MT-QWALE and fine-tune, --precision fp32 and bf16
#    alternated, ROUNDS rounds; steps/s on the wall and per CPU second;
#  - the learner: mtq-bench learner at batch 256 and 64, --gemm eigen and
#    onednn-bf16, beside PyTorch's update (the peer yardstick) in fp32 and
#    under CPU bf16 autocast (bench/sac_torch_bf16.py), one thread each
#    (torch's OpenMP and its OpenBLAS pool both held to one).
# One JSON line per run on stdout, then the ratios (best run of each, the
# figure least moved by other load on a shared machine).
#   bench/bf16_ab.sh [BUILD_DIR] [ROUNDS] [STEPS]
set -euo pipefail
build=${1:-build}
rounds=${2:-2}
steps=${3:-10000}
root=$(cd "$(dirname "$0")/.." && pwd)
peer=${MTQ_TORCH_PEER:-$root/../shared/peers/sac_torch_update_bench.py}
py=/usr/bin/python3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
out=$work/rows.jsonl

life() {  # METHOD PRECISION ROUND
  local dir=$work/life-$1-$2-$3
  local t0 cpu
  /usr/bin/time -f "%U %S" -o "$dir.time" "$build/bin/mtq-single-life" \
    --config "$root/deploy/configs/hard_lives.pbtxt" --prior-dir "$root/deploy/prior" \
    --lives "$root/deploy/prior/hard_lives.jsonl" --tasks pick-place --per-task 1 --masking off \
    --methods "$1" --max-steps "$steps" --precision "$2" --progress-every 0 \
    --run-dir "$dir" > "$dir.log" 2>&1
  cpu=$(awk '{print $1 + $2}' "$dir.time")
  $py - "$dir/results/lives.jsonl" "$cpu" "$1" "$2" <<'PY'
import json, sys
row = json.loads(open(sys.argv[1]).readline())
cpu = float(sys.argv[2])
print(json.dumps({"bench": "life", "method": sys.argv[3], "precision": row["precision"],
                  "task": row["task"], "seed": row["seed"], "success": row["success"],
                  "steps": row["steps"], "sac_updates": row["sac_updates"],
                  "wall_s": round(row["wall_s"], 2), "cpu_s": round(cpu, 2),
                  "steps_per_s": round(row["steps"] / row["wall_s"], 1),
                  "steps_per_cpu_s": round(row["steps"] / cpu, 1)}))
PY
}

for r in $(seq "$rounds"); do
  for m in mt-qwale mt-sac-finetune; do
    for p in fp32 bf16; do life "$m" "$p" "$r" | tee -a "$out"; done
  done
  for b in 256 64; do
    u=300; [ "$b" -le 64 ] && u=600
    for g in eigen onednn-bf16; do
      "$build/bin/mtq-bench" learner --batch "$b" --threads 1 --updates "$u" --gemm "$g" --json |
        tee -a "$out"
    done
    if $py -c "import torch" 2>/dev/null; then
      env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE OPENBLAS_NUM_THREADS=1 $py "$peer" --threads 1 --batch "$b" --updates "$u" | tee -a "$out"
      env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE OPENBLAS_NUM_THREADS=1 $py "$root/bench/sac_torch_bf16.py" --peer "$peer" --threads 1 --batch "$b" --updates "$u" |
        tee -a "$out"
    fi
  done
done

$py - "$out" <<'PY'
import collections, json, sys
best = collections.defaultdict(float)
for line in open(sys.argv[1]):
    j = json.loads(line)
    if j.get("bench") == "life":
        best[("life", j["method"], j["precision"])] = max(
            best[("life", j["method"], j["precision"])], j["steps_per_cpu_s"])
        best[("life-wall", j["method"], j["precision"])] = max(
            best[("life-wall", j["method"], j["precision"])], j["steps_per_s"])
    elif j.get("bench") == "learner":
        best[("mtq", j["batch"], j["precision"])] = max(best[("mtq", j["batch"], j["precision"])],
                                                        j["updates_per_s"])
        best[("peak", j["batch"], j["precision"])] = j["gemm_peak_gflops_256"]
        best[("frac", j["batch"], j["precision"])] = j["fraction_of_peak"]
    elif "peer" in j:
        k = ("torch", j["batch"], j.get("autocast", "fp32"))
        best[k] = max(best[k], j["updates_per_s"])
for m in ("mt-qwale", "mt-sac-finetune"):
    f, b = best[("life", m, "fp32")], best[("life", m, "bf16")]
    fw, bw = best[("life-wall", m, "fp32")], best[("life-wall", m, "bf16")]
    print(f"life {m}: fp32 {f:.1f}, bf16 {b:.1f} steps per CPU second, bf16/fp32 {b / f:.2f} "
          f"(wall: {fw:.1f}, {bw:.1f}, {bw / fw:.2f})")
for batch in (256, 64):
    f, b = best[("mtq", batch, "fp32")], best[("mtq", batch, "bf16")]
    line = f"learner batch {batch}: fp32 {f:.1f}, bf16 {b:.1f} updates/s, bf16/fp32 {b / f:.2f}"
    tf, tb = best.get(("torch", batch, "fp32")), best.get(("torch", batch, "bf16"))
    if tf and tb:
        line += (f"; torch fp32 {tf:.1f}, autocast bf16 {tb:.1f}; mtq bf16 / torch fp32 "
                 f"{b / tf:.2f}, / torch bf16 {b / tb:.2f}")
    line += (f"; bf16 peak (256^3, conversions in) {best[('peak', batch, 'bf16')]:.0f} GFLOP/s, "
             f"update at {best[('frac', batch, 'bf16')]:.2f} of it")
    print(line)
PY
