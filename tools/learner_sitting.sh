#!/usr/bin/env bash
# One learner benchmark sitting for docs/BENCHMARKS.md, as JSON lines on stdout: the FP32 peak
# (dgn bench peak), then three interleaved rounds of burn's fused learner, burn's reference
# learner and PyTorch, one after the other, never at once; then the paper preset once.
# Usage: tools/learner_sitting.sh [PYTHON] > sitting.jsonl && python3 tools/learner_ratios.py sitting.jsonl
#   PYTHON: a python with torch (default: python3). Build first: cargo build --release.
set -euo pipefail
cd "$(dirname "$0")/.."
py=${1:-python3}
dgn=target/release/dgn
$dgn bench peak --json
for round in 1 2 3; do
  for threads in 1 2; do
    $dgn bench learner --preset cpu --threads $threads --iters 30 --json
    $dgn bench learner --preset cpu --threads $threads --iters 30 --learner burn --json
    $py tools/bench_torch_learner.py --preset cpu --threads $threads --iters 30 --json
  done
done
$dgn bench learner --preset paper --threads 2 --iters 8 --json
$dgn bench learner --preset paper --threads 2 --iters 8 --learner burn --json
$py tools/bench_torch_learner.py --preset paper --threads 2 --iters 8 --json
