// Quadrotor with 1 and 2 camera-feature pairs, N = 20.
#include "bench_loop.hpp"

using namespace pnmpc::bench;

void BM_QuadPairs_1_20(benchmark::State& s) { BM_QuadPairs<1, 20>(s); }
PNMPC_LOOP_BENCHMARK(BM_QuadPairs_1_20);
void BM_QuadPairs_2_20(benchmark::State& s) { BM_QuadPairs<2, 20>(s); }
PNMPC_LOOP_BENCHMARK(BM_QuadPairs_2_20);
void BM_QuadParts_2_20(benchmark::State& s) { BM_QuadParts<2, 20>(s); }
PNMPC_LOOP_BENCHMARK(BM_QuadParts_2_20);
