#!/usr/bin/env bash
# The test suite under AddressSanitizer (with leak detection) and UndefinedBehaviorSanitizer, in
# its own build folder build-asan: clang (GCC's instrumentation of the same code compiles five
# times slower), -DPNMPC_SANITIZE=ON (-O1, line tables, every UB report fatal, the UBSan checks
# of cmake/pnmpcWarnings.cmake), a Debug build so that Eigen's assertions (index and size
# checks) are on as well.
#   scripts/sanitize.sh          every test executable, pnmpc-qp and pnmpc-sim (target
#                                pnmpc_tests); every test but the package test (it builds a
#                                consumer with the system compiler). The test command runs this.
#   scripts/sanitize.sh --quick  the QP solver's suites (but the allocation counts, which skip
#                                themselves under the sanitizers, and the Ipopt comparison) and
#                                the optimal-control core's (test_core): a few minutes.
# Cost on two cores (clang 14): about 13 CPU-minutes to compile everything, 2 to run it. With
# every UBSan check on (PNMPC_SANITIZE_ALL_UB=ON) the compile takes 1.6 times as long and the
# closed-loop tests run 8 times slower (33.7 s instead of 4.4 s for the quad hover-to-hover).
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${PNMPC_JOBS:-$(nproc)}
all=1
[ "${1:-}" = "--quick" ] && all=0
# The test executables of the quick run; ctest selects their tests by label (each discovered
# test is labelled with its executable's name, tests/CMakeLists.txt).
targets=(
  qp_random_test qp_solver_test qp_warm_test qp_maros_test qp_io_test  # tests/qp
  test_core                                                            # tests/core
)
selection=$(IFS=';'; echo "${targets[*]}")
CC=${CC:-clang} CXX=${CXX:-clang++} cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug \
  -DPNMPC_SANITIZE=ON -DPNMPC_BUILD_BENCHMARKS=OFF "-DPNMPC_SIM_CONFIGS=4,2,20;6,2,20;6,3,20" \
  "-DPNMPC_TEST_SELECTION=$selection"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
if [ $all = 1 ]; then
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
