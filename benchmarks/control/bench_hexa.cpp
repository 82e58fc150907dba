// Tilted hexarotor, two cameras, three pairs, N = 10 and 20.
#include "bench_loop.hpp"

namespace pnmpc::bench {
namespace {

template <int N>
void BM_HexaThreePairs(benchmark::State& state) {
  using C = PerceptiveController<6, 3, N>;
  runLoop<C>(state, hexaConfig<N>(), hexaMarkers(), hoverAt(0.3, 0.0, 1.0, 0.35),
             hoverAt(0.0, 0.0, 1.0), 1500);
}

}  // namespace
}  // namespace pnmpc::bench

using namespace pnmpc::bench;

void BM_HexaThreePairs_10(benchmark::State& s) { BM_HexaThreePairs<10>(s); }
PNMPC_LOOP_BENCHMARK(BM_HexaThreePairs_10);
void BM_HexaThreePairs_20(benchmark::State& s) { BM_HexaThreePairs<20>(s); }
PNMPC_LOOP_BENCHMARK(BM_HexaThreePairs_20);
