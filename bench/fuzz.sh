#!/usr/bin/env bash
# The wire fuzzer (tests/resilience/wire_fuzz_test.cc) for a fixed time a
# target: every wire decoder and topic handler under seeded mutations, each
# target's runs, undecodable, refused and accepted counts as a JSON line.
#
#   bench/fuzz.sh [BUILD_DIR=build] [SECONDS=60]
#
# CI runs the same targets for 0.5 s each (ctest).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="${1:-build}"
SECS="${2:-60}"
echo "command: bench/fuzz.sh $BUILD $SECS  (commit $(git -C "$ROOT" rev-parse --short HEAD), CPU: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(grep -q avx512f /proc/cpuinfo && echo AVX-512 || echo 'AVX2, no AVX-512'))"
MTQ_FUZZ_SECONDS="$SECS" "$ROOT/$BUILD/tests/wire_fuzz_test" 2>&1 |
  grep -a -E '^fuzz: |FAILED|PASSED|Failure' | sed 's/^fuzz: //'
