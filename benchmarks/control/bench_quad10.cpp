// Quadrotor with 1 and 2 camera-feature pairs, N = 10.
#include "bench_loop.hpp"

using namespace pnmpc::bench;

void BM_QuadPairs_1_10(benchmark::State& s) { BM_QuadPairs<1, 10>(s); }
PNMPC_LOOP_BENCHMARK(BM_QuadPairs_1_10);
void BM_QuadPairs_2_10(benchmark::State& s) { BM_QuadPairs<2, 10>(s); }
PNMPC_LOOP_BENCHMARK(BM_QuadPairs_2_10);
