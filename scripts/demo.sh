#!/usr/bin/env bash
# The README's first command: set up, build in Release, run the closed-loop quadrotor demo (the
# paper's hover-to-hover experiment, scenario 1) through pnmpc-sim, print its summary and write
# its plots to out/quad_hover_to_hover/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# Only the controller configurations of the shipped scenarios are compiled here (quad with two
# pairs, hexa with three, horizon 20); a plain build compiles all of them.
cmake -S . -B build-demo -DCMAKE_BUILD_TYPE=Release -DPNMPC_BUILD_TESTS=OFF \
  -DPNMPC_BUILD_BENCHMARKS=OFF "-DPNMPC_SIM_ROTORS=4;6" "-DPNMPC_SIM_PAIRS=2;3" \
  "-DPNMPC_SIM_HORIZONS=20" >/dev/null
cmake --build build-demo -j"$(nproc)" --target pnmpc-sim pnmpc-model-demo
./build-demo/examples/model/pnmpc-model-demo
./build-demo/examples/sim/pnmpc-sim examples/scenarios/quad_hover_to_hover.yaml \
  --out out/quad_hover_to_hover --plot
echo "plots: out/quad_hover_to_hover/*.png"
