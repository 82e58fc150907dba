# One executable, one translation unit per controller configuration (they compile in parallel).
pnmpc_add_benchmark(bench_controller
  SOURCES bench_main.cpp bench_seed.cpp bench_quad10.cpp bench_quad20.cpp bench_hexa.cpp)
target_include_directories(bench_controller PRIVATE ${PROJECT_SOURCE_DIR}/tests)
