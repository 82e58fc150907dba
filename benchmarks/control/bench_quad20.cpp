// Quadrotor with 1 and 2 camera-feature pairs, N = 20.
#include "bench_loop.hpp"

using namespace pnmpc::bench;

PNMPC_LOOP_BENCHMARK(BM_QuadPairs<1, 20>);
PNMPC_LOOP_BENCHMARK(BM_QuadPairs<2, 20>);
