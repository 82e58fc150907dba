#include "bench_loop.hpp"

namespace pnmpc::bench {
namespace {

// The seed-size configuration (seedConfig) on 1 m position steps.
void BM_SeedQuad(benchmark::State& state) {
  using C = PerceptiveController<4, 0, 10, true>;
  runLoop<C>(state, seedConfig(), {}, hoverAt(1.0, 0.0, 1.0), hoverAt(0.0, 0.0, 1.0), 1500);
}

// Its parts (linearize, condense, predictive QP), each timed on its own (runParts).
void BM_SeedParts(benchmark::State& state) {
  using C = PerceptiveController<4, 0, 10, true>;
  runParts<C>(state, seedConfig(), {}, hoverAt(1.0, 0.0, 1.0), hoverAt(0.0, 0.0, 1.0), 1500);
}

}  // namespace
}  // namespace pnmpc::bench

using namespace pnmpc::bench;

PNMPC_LOOP_BENCHMARK(BM_SeedQuad);
PNMPC_LOOP_BENCHMARK(BM_SeedParts);
