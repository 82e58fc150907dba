pnmpc_add_benchmark(bench_controller SOURCES bench_controller.cpp)
target_include_directories(bench_controller PRIVATE ${PROJECT_SOURCE_DIR}/tests)
