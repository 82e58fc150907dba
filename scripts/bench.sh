#!/usr/bin/env bash
# Builds every benchmark in Release (-O3 -march=native) in build-bench and runs them in one
# sitting, so that their figures can be compared by ratios within one run (the machine is
# shared; see docs/control.md "Speed", docs/qp.md "Measured", docs/robustness.md "Bounded time"):
#   scripts/bench.sh                 all benchmarks (the 5-minute worst-step run takes ~40 s)
#   scripts/bench.sh 'QuadPairs_2_20|QpSequence'   only those matching the filter
# Figures: PNMPC_WORST_CSV=build-bench/worst.csv scripts/bench.sh WorstStep, then
#   /usr/bin/python3 scripts/plot_timing.py build-bench/worst.csv docs/figures/worst_step.png
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
filter=${1:-.}
cmake -S . -B build-bench -DCMAKE_BUILD_TYPE=Release -DPNMPC_BUILD_TESTS=OFF \
  -DPNMPC_BUILD_EXAMPLES=OFF -DPNMPC_BUILD_BENCHMARKS=ON -DPNMPC_BUILD_CONTROLLER_BENCHMARKS=ON
cmake --build build-bench -j"${PNMPC_JOBS:-$(nproc)}"
for b in build-bench/benchmarks/*/bench_* build-bench/benchmarks/qp/qp_sequence_benchmark; do
  [ -x "$b" ] || continue
  echo "== $b"
  "$b" --benchmark_filter="$filter"
done
