#!/usr/bin/env bash
# One sitting of headless-rendering benchmarks (docs/BENCHMARKS.md, issue 10): three interleaved
# rounds of dgn-rs (4 and 0 multisamples, 320x240; 640x480) and robosuite 1.4.1's twin.
# Usage: tools/render_sitting.sh [DGN_BINARY] > sitting.out   (after cargo build --release)
set -euo pipefail
cd "$(dirname "$0")/.."
dgn=${1:-target/release/dgn}
py=${PYTHON:-/work/venv-rs/bin/python}
for r in 1 2 3; do
  echo "round $r $(date -u +%H:%M:%S) load $(cut -d' ' -f1-3 /proc/loadavg)"
  "$dgn" bench render --json
  "$dgn" bench render --msaa 0 --json
  "$py" tools/bench_robosuite_render.py --json 2>/dev/null | tail -1
  "$dgn" bench render --size 640x480 --frames 100 --json
  "$py" tools/bench_robosuite_render.py --size 640x480 --frames 100 --json 2>/dev/null | tail -1
done
