# Whether bf16 products (single_life.precision: bf16, core/nn/gemm.h's
# onednn-bf16) leave the single lives' results unchanged: the strong prior's
# first 40 fixture-task hard lives of the single-life protocol's stratum B,
# MT-QWALE and fine-tune, in fp32 (B's own rows of them: committed where
# single-life.yaml's B@30000 keeps its rows, which then finds them done) and
# again in bf16, paired life by life. Fixed before the lives ran; a change is
# a new file.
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
legs: [B@30000, EQ@30000, EF@30000]

statistics:                      # as single-life.yaml's
  compare: [mt-qwale@bf16, mt-qwale]
  baseline: mt-sac-frozen
  level: 0.95
  bootstrap_reps: 10000
  bootstrap_seed: 0
  wilcoxon_exact_max: 50

strata:
  # single-life.yaml's stratum B (prior, config, masking, title as there;
  # tests/launcher/test_protocol.py checks), cut to its first 40 fixture lives
  # and the two learners: rows B@30000 there counts as its own.
  - id: B
    title: strong prior, goal visible
    prior: deploy/prior
    config: deploy/configs/hard_lives.pbtxt
    masking: "off"
    methods: [mt-qwale, mt-sac-finetune]
    waves:
      - tasks: [window-close, drawer-open, button-press-topdown, drawer-close, window-open]
        first: 40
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
