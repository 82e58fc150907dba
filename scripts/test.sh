#!/usr/bin/env bash
# The README's second command: set up, build everything with warnings as errors, check the
# formatting, run the whole test suite, run it again under the sanitizers, fuzz.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
jobs=$(nproc)
# pnmpc-sim is compiled for the configurations its scenarios and tests use (a plain build
# compiles all 18 of DESIGN.md); the controller configurations the tests, examples and pnmpc-sim
# share are compiled once (pnmpc_controllers, cmake/pnmpcControllers.cmake). The benchmarks are
# left to scripts/bench.sh (which builds and runs all of them, at -O3): with the sanitizer run
# below they would take this command past 20 minutes on two cores. -O2 instead of the Release
# default -O3: GCC 12 compiles a controller configuration in 46 instead of 60 CPU-s, and the
# tests check results, not speed.
source scripts/generator.sh
pnmpc_generator build-test
cmake "${generator[@]}" -S . -B build-test -DCMAKE_BUILD_TYPE=Release \
  "-DCMAKE_CXX_FLAGS_RELEASE=-O2 -DNDEBUG" -DPNMPC_WERROR=ON "-DPNMPC_SIM_CONFIGS=4,2,20;6,2,20;6,3,20" -DPNMPC_BUILD_BENCHMARKS=OFF
cmake --build build-test -j"$jobs"
bash scripts/check-format.sh
(cd build-test && ctest --output-on-failure -j"$jobs")
# The suite again under AddressSanitizer and UndefinedBehaviorSanitizer (clang, Debug,
# build-asan): every test executable but the allocation counts (which skip themselves there).
bash scripts/sanitize.sh
# Bounded fuzzing of the QP solver, the .qp reader and the scenario parser (clang, libFuzzer):
# a fixed seed and a fixed number of runs, the same on every machine; scripts/fuzz.sh 600 is the
# long (timed) run.
PNMPC_FUZZ_SEED=1 PNMPC_FUZZ_RUNS=2000 bash scripts/fuzz.sh
