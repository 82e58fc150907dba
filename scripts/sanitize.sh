#!/usr/bin/env bash
# Test suites under AddressSanitizer (with leak detection) and UndefinedBehaviorSanitizer, in
# their own build folder build-asan: clang (GCC's instrumentation of the same code compiles five
# times slower), -DPNMPC_SANITIZE=ON (-O1, line tables, every UB report fatal, the UBSan checks
# of cmake/pnmpcWarnings.cmake), a Debug build so that Eigen's assertions (index and size
# checks) are on as well.
#   scripts/sanitize.sh          (the test command) every test executable but the allocation
#                                counts (qp_alloc_test; they skip themselves under the
#                                sanitizers, and the other executables' allocation tests do
#                                too): the QP solver, the core, the model, perception, vision,
#                                the controller (OCP, closed loop, bad-input catalogue, SQP
#                                against Ipopt), the simulator (units, end to end with
#                                pnmpc-sim, the fault scenarios)
#   scripts/sanitize.sh --quick  the QP solver's suites and the core's (test_core)
#   scripts/sanitize.sh --all    every test executable, pnmpc-qp and pnmpc-sim (target
#                                pnmpc_tests); every test but the package test (it builds a
#                                consumer with the system compiler)
# Only the controller configurations the tests use are compiled (pnmpc_controllers: 4,2,20 for
# the quad tests, 6,0,20 for the tilted hexa; pnmpc-sim: 4,2,20 and 6,2,20 for the simulator
# tests); costs in docs/robustness.md, "The sanitizer build".
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${PNMPC_JOBS:-$(nproc)}
mode=default
case "${1:-}" in
  --quick) mode=quick ;;
  --all) mode=all ;;
  "") ;;
  *) echo "usage: $0 [--quick|--all]" >&2; exit 2 ;;
esac
# The test executables of the default and quick runs; ctest selects their tests by label (each
# discovered test is labelled with its executable's name, tests/CMakeLists.txt).
targets=(
  qp_random_test qp_solver_test qp_warm_test qp_maros_test qp_io_test  # tests/qp
  test_core                                                            # tests/core
)
if [ $mode = default ]; then
  targets+=(
    qp_ipopt_test test_core_ipopt test_model                           # tests/qp, core, model
    test_perception_geometry test_marker_covariance test_feature_ekf   # tests/perception
    test_vision_detection test_covariance_monte_carlo test_vision_pipeline  # tests/vision
    test_gtmr_ocp test_gtmr_sqp_ipopt test_closed_loop test_bad_input  # tests/control
    test_sim_units test_sim test_sim_faults                            # tests/sim
  )
fi
selection=$(IFS=';'; echo "${targets[*]}")
source scripts/generator.sh
pnmpc_generator build-asan
CC=${CC:-clang} CXX=${CXX:-clang++} cmake "${generator[@]}" -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug \
  -DPNMPC_SANITIZE=ON -DPNMPC_BUILD_BENCHMARKS=OFF "-DPNMPC_SIM_CONFIGS=4,2,20;6,2,20" \
  "-DPNMPC_PREBUILT_CONTROLLERS=4,2,20;6,2,20;6,0,20" "-DPNMPC_TEST_SELECTION=$selection"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
if [ $mode = all ]; then
  cmake --build build-asan -j"$jobs" --target pnmpc_tests
  cd build-asan
  ctest --output-on-failure -j"$jobs" -E '^package\.'
  exit 0
fi
# One parallel build of the selection (target pnmpc_tests_selected, tests/CMakeLists.txt); the
# tests of the executables that are configured here (Ipopt may be missing) run by label.
cmake --build build-asan -j"$jobs" --target pnmpc_tests_selected
built=()
for t in "${targets[@]}"; do
  if [ -n "$(find build-asan/tests -name "$t" -type f -perm -u+x -print -quit)" ]; then
    built+=("$t")
  else
    echo "sanitize: $t is not configured here (missing dependency), skipped"
  fi
done
labels=$(IFS='|'; echo "${built[*]}")
cd build-asan
ctest --output-on-failure -j"$jobs" -L "^($labels)\$"
