#!/usr/bin/env bash
# The README's first command: set up, build in Release, run the main demo.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DPNMPC_BUILD_TESTS=OFF -DPNMPC_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build -j"$(nproc)" --target pnmpc-model-demo
./build/examples/model/pnmpc-model-demo
