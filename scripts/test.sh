#!/usr/bin/env bash
# The README's second command: set up, build everything with warnings as errors, check the
# formatting, run the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
jobs=$(nproc)
cmake -S . -B build-test -DCMAKE_BUILD_TYPE=Release -DPNMPC_WERROR=ON
cmake --build build-test -j"$jobs"
bash scripts/check-format.sh
cd build-test
ctest --output-on-failure -j"$jobs"
