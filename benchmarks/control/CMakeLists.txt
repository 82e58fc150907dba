# One executable, one translation unit per controller configuration (they compile in parallel).
# Seven configurations at about 80 CPU-seconds each: the test command (scripts/test.sh) leaves
# them out to keep CI within its time (PNMPC_BUILD_CONTROLLER_BENCHMARKS=OFF); scripts/bench.sh
# builds and runs them.
if(NOT PNMPC_BUILD_CONTROLLER_BENCHMARKS)
  return()
endif()
pnmpc_add_benchmark(bench_controller
  SOURCES bench_main.cpp bench_host.cpp bench_seed.cpp bench_quad10.cpp bench_quad20.cpp bench_hexa.cpp
  LIBS pnmpc_controllers)
target_include_directories(bench_controller PRIVATE ${PROJECT_SOURCE_DIR}/tests)
