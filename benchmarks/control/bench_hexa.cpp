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

// The same loop with constraints in play: hovers at +-0.8 rad of roll (46 deg) demanded, twice
// the 23.2 deg the thrust bounds allow in hover (pnmpc-model-demo), alternately at x = +-0.3 m:
// the plans hold thrust bounds active in about 60 % of the steps (active_step_percent), and
// each switch starts with saturated thrust rates. (BM_HexaThreePairs' 20 deg are within the
// bounds: its QPs have no active bound or row.)
template <int N>
void BM_HexaBoundsActive(benchmark::State& state) {
  using C = PerceptiveController<6, 3, N>;
  runLoop<C>(state, hexaConfig<N>(), hexaMarkers(), hoverAt(0.3, 0.0, 1.0, 0.8),
             hoverAt(-0.3, 0.0, 1.0, -0.8), 1500);
}

}  // namespace
}  // namespace pnmpc::bench

using namespace pnmpc::bench;

void BM_HexaThreePairs_10(benchmark::State& s) { BM_HexaThreePairs<10>(s); }
PNMPC_LOOP_BENCHMARK(BM_HexaThreePairs_10);
void BM_HexaThreePairs_20(benchmark::State& s) { BM_HexaThreePairs<20>(s); }
PNMPC_LOOP_BENCHMARK(BM_HexaThreePairs_20);
void BM_HexaBoundsActive_20(benchmark::State& s) { BM_HexaBoundsActive<20>(s); }
PNMPC_LOOP_BENCHMARK(BM_HexaBoundsActive_20);
