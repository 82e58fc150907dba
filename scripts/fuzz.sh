#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz/ with clang in build-fuzz and runs each for a
# bounded time:
#   scripts/fuzz.sh [seconds-per-target]      (default 20; e.g. 600 for a longer run)
# PNMPC_FUZZ_SEED fixes libFuzzer's seed (0, the default, draws one); CI uses a fixed seed.
# Exits non-zero when a target crashes, leaks, times out or breaks an oracle; the input is kept in
# build-fuzz/artifacts/<target>/. The corpus a run grows is kept in build-fuzz/corpus/<target>/
# (the seeds of tests/fuzz/corpus/ are only read), so that later runs continue from it.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-20}
# PNMPC_FUZZ_RUNS=N: N executions per target instead of a time, so that with a fixed seed the run
# is the same on every machine (a timed run explores as far as the machine's speed takes it: the
# CI of session 4 met two old bugs that way). The test command uses it.
limit=(-max_total_time="$seconds")
[ -n "${PNMPC_FUZZ_RUNS:-}" ] && limit=(-runs="$PNMPC_FUZZ_RUNS")
jobs=${PNMPC_JOBS:-$(nproc)}
targets=(fuzz_qp fuzz_qp_file fuzz_scenario)
source scripts/generator.sh
pnmpc_generator build-fuzz
CC=clang CXX=clang++ cmake "${generator[@]}" -S . -B build-fuzz -DCMAKE_BUILD_TYPE=Debug -DPNMPC_BUILD_FUZZERS=ON \
  -DPNMPC_BUILD_TESTS=OFF -DPNMPC_BUILD_BENCHMARKS=OFF -DPNMPC_BUILD_EXAMPLES=OFF \
  -DPNMPC_WITH_VISION=OFF
cmake --build build-fuzz -j"$jobs" --target pnmpc_fuzzers
shared=$(sed -n 's/^PNMPC_SHARED_DIR:PATH=//p' build-fuzz/CMakeCache.txt)
failed=()
summary=""
for t in "${targets[@]}"; do
  work=build-fuzz/corpus/$t art=build-fuzz/artifacts/$t log=build-fuzz/$t.log
  mkdir -p "$work" "$art"
  dirs=("$work" "tests/fuzz/corpus/$t")
  extra=()
  if [ "$t" = fuzz_qp_file ]; then
    extra=(-max_len=16384)
    # The shared Maros-Meszaros files as further (read-only) seeds, when present; not copied.
    [ -d "$shared/qp" ] && dirs+=("$shared/qp")
  fi
  [ "$t" = fuzz_scenario ] && extra=(-dict=tests/fuzz/scenario.dict)
  echo "fuzz: $t for ${seconds}s (corpus ${dirs[*]})"
  rc=0
  "build-fuzz/tests/fuzz/$t" "${limit[@]}" -seed="${PNMPC_FUZZ_SEED:-0}" -timeout=10 \
    -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$art/" "${extra[@]}" "${dirs[@]}" >"$log" 2>&1 || rc=$?
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  size=$(find "$work" -type f | wc -l)
  line="$t: ${runs:-?} runs, ${speed:-?} exec/s, cov ${cov:-?}, ft ${ft:-?}, corpus $size"
  if [ "$rc" -ne 0 ]; then
    failed+=("$t")
    line="$line: FAILED (exit $rc, see $log and $art/)"
    grep -E "^(==[0-9]+==ERROR|SUMMARY|fuzz_[a-z_]+ finding)" "$log" | head -5 || true
  fi
  echo "$line"
  summary+="$line"$'\n'
done
what="${seconds}s"
[ -n "${PNMPC_FUZZ_RUNS:-}" ] && what="$PNMPC_FUZZ_RUNS runs"
echo "fuzz summary ($what per target):"
printf '%s' "$summary"
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: FAILED: ${failed[*]}"
  exit 1
fi
