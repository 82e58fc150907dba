pnmpc_add_benchmark(bench_model SOURCES bench_rk4.cpp)
