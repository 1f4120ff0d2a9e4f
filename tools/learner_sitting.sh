#!/usr/bin/env bash
# One benchmark sitting for docs/BENCHMARKS.md: burn (fused and reference critic paths) and
# PyTorch, one after the other, never at once, two interleaved rounds, as JSON lines; then the
# ratios. Usage: tools/learner_sitting.sh [PYTHON] > sitting.jsonl  (ratios go to stderr)
#   PYTHON: a python with torch (default: python3). Build first: cargo build --release.
set -euo pipefail
cd "$(dirname "$0")/.."
py=${1:-python3}
dgn=target/release/dgn
for round in 1 2; do
  for threads in 1 2; do
    $dgn bench learner --preset cpu --threads $threads --iters 30 --json
    $dgn bench learner --preset cpu --threads $threads --iters 30 --learner burn --json
    $py tools/bench_torch_learner.py --preset cpu --threads $threads --iters 30 --json
  done
done
$dgn bench learner --preset paper --threads 2 --iters 8 --json
$dgn bench learner --preset paper --threads 2 --iters 8 --learner burn --json
$py tools/bench_torch_learner.py --preset paper --threads 2 --iters 8 --json
