pnmpc_add_benchmark(bench_core_rti SOURCES bench_rti.cpp)
target_include_directories(bench_core_rti PRIVATE ${PROJECT_SOURCE_DIR}/tests)
