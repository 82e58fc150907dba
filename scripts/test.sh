#!/usr/bin/env bash
# The README's second command: set up, build everything with warnings as errors, check the
# formatting, run the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
jobs=$(nproc)
# pnmpc-sim is compiled for the configurations its scenarios and tests use (a plain build
# compiles all 18 of DESIGN.md): every configuration costs over a minute of compilation. For the
# same reason the controller benchmarks (seven configurations, ~5 min on two cores) are left to
# scripts/bench.sh; the QP, core and model benchmarks are built here.
cmake -S . -B build-test -DCMAKE_BUILD_TYPE=Release -DPNMPC_WERROR=ON "-DPNMPC_SIM_ROTORS=4;6" \
  "-DPNMPC_SIM_PAIRS=2;3" "-DPNMPC_SIM_HORIZONS=20" -DPNMPC_BUILD_CONTROLLER_BENCHMARKS=OFF
cmake --build build-test -j"$jobs"
bash scripts/check-format.sh
(cd build-test && ctest --output-on-failure -j"$jobs")
# Bounded fuzzing of the QP solver, the .qp reader and the scenario parser (clang, libFuzzer);
# scripts/fuzz.sh 600 is the long run. The sanitizer build (scripts/sanitize.sh, ~40 min on two
# cores) is not part of this command.
PNMPC_FUZZ_SEED=1 bash scripts/fuzz.sh 10
