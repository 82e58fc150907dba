#!/usr/bin/env bash
# The test suites that compile quickly, under AddressSanitizer (with leak detection) and
# UndefinedBehaviorSanitizer, in their own build folder build-asan (GCC, -DPNMPC_SANITIZE=ON:
# -O1 -g, every UB report fatal; a Debug build, so Eigen's assertions are on as well).
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${PNMPC_JOBS:-1}
# The test executables built and run here; ctest selects their tests by label (each discovered
# test is labelled with its executable's name, tests/CMakeLists.txt).
targets=(
  qp_random_test qp_solver_test qp_warm_test qp_alloc_test qp_maros_test qp_io_test
  qp_ipopt_test                                    # tests/qp (Ipopt: a test-only reference)
  test_core test_core_ipopt                        # tests/core
  test_model                                       # tests/model
  test_perception_geometry test_marker_covariance test_feature_ekf  # tests/perception
  test_sim_units                                   # tests/sim: parser, reference, plant, metrics
)
# Not here: tests/control (test_gtmr_ocp, test_closed_loop, test_gtmr_sqp_ipopt), test_sim (the
# end-to-end tests, linked against pnmpc_sim_dispatch), pnmpc-sim and the package test. Each of
# their translation units instantiates the full GTMR controller, which costs minutes of
# compilation per configuration (several times more with the sanitizers) on this machine.
# tests/vision is not here either (OpenCV's own code is not instrumented).
CC=${CC:-gcc} CXX=${CXX:-g++} cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug \
  -DPNMPC_SANITIZE=ON -DPNMPC_BUILD_BENCHMARKS=OFF -DPNMPC_SIM_NMPC=OFF
known=$(cmake --build build-asan --target help)
for t in "${targets[@]}"; do
  if grep -qx "\.\.\. $t" <<<"$known"; then
    cmake --build build-asan -j"$jobs" --target "$t"
  else
    echo "sanitize: target $t is not configured here (missing dependency), skipped"
  fi
done
labels=$(IFS='|'; echo "${targets[*]}")
cd build-asan
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
ctest --output-on-failure -j"$jobs" -L "^($labels)\$"
