# Run: cmake --build build --target qp_sequence_benchmark && ./build/benchmarks/qp/qp_sequence_benchmark
pnmpc_add_benchmark(qp_sequence_benchmark SOURCES qp_sequence_benchmark.cpp)
target_compile_options(qp_sequence_benchmark PRIVATE -O3
                       "$<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized;-Wno-uninitialized>")
