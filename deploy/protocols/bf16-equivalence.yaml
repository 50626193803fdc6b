# Whether bf16 products (single_life.precision: bf16, core/nn/gemm.h's
# onednn-bf16) leave the single lives' results unchanged: the strong prior's
# first 40 fixture-task hard lives of the single-life protocol's stratum B,
# MT-QWALE and fine-tune, rerun in bf16 and paired life by life with B's fp32
# rows of them (which single-life.yaml's B@30000 leg commits). Fixed before
# the lives ran; a change is a new file.
#
#   launch/mtq protocol --protocol deploy/protocols/bf16-equivalence.yaml status|run|collect|report
#
# Equivalence, decided in advance: for each method, the success difference
# (bf16 minus fp32) with its Newcombe paired interval inside [-0.1, +0.1],
# and the interval of the median paired steps ratio (bf16 / fp32, lives both
# solve) containing 1. Otherwise bf16 changes the results and stays opt-in.
protocol: bf16-equivalence
title: bf16 against fp32 in single lives
report: report-bf16-equivalence  # ROWS/report-bf16-equivalence.md and .json
rows: docs/results/protocol      # beside single-life.yaml's rows: B's fp32 rows are read there
runs: runs/protocol
jobs: 2
frozen_salt: 1
legs: [EQ@30000, EF@30000]

statistics:                      # as single-life.yaml's
  compare: [mt-qwale@bf16, mt-qwale]
  baseline: mt-sac-frozen
  level: 0.95
  bootstrap_reps: 10000
  bootstrap_seed: 0
  wilcoxon_exact_max: 50

strata:
  # single-life.yaml's stratum B, as it is there (tests/launcher/test_protocol.py
  # checks that the two agree): only read here, for its fp32 rows.
  - id: B
    title: strong prior, goal visible
    prior: deploy/prior
    config: deploy/configs/hard_lives.pbtxt
    masking: "off"
    methods: [mt-qwale, mt-sac-finetune, mt-sac-frozen]
    waves:
      - tasks: [window-close, drawer-open, button-press-topdown, drawer-close, window-open]
      - tasks: [pick-place, push]
        per_task: 10
  - id: EQ
    title: strong prior, goal visible, MT-QWALE in bf16 against B's fp32
    prior: deploy/prior
    config: deploy/configs/hard_lives.pbtxt
    masking: "off"
    precision: bf16
    methods: [mt-qwale]
    compare: [mt-qwale@bf16, mt-qwale]
    rows_from: B
    waves:
      - tasks: [window-close, drawer-open, button-press-topdown, drawer-close, window-open]
        first: 40
  - id: EF
    title: strong prior, goal visible, fine-tune in bf16 against B's fp32
    prior: deploy/prior
    config: deploy/configs/hard_lives.pbtxt
    masking: "off"
    precision: bf16
    methods: [mt-sac-finetune]
    compare: [mt-sac-finetune@bf16, mt-sac-finetune]
    rows_from: B
    waves:
      - tasks: [window-close, drawer-open, button-press-topdown, drawer-close, window-open]
        first: 40
