#include "bench_loop.hpp"

namespace pnmpc::bench {
namespace {

// The seed-size configuration (seedConfig) on 1 m position steps.
void BM_SeedQuad(benchmark::State& state) {
  using C = PerceptiveController<4, 0, 10, true>;
  runLoop<C>(state, seedConfig(), {}, hoverAt(1.0, 0.0, 1.0), hoverAt(0.0, 0.0, 1.0), 1500);
}

// The same with QpStart::Warm: nothing of the QP in prepare(); feedback() factorises H and starts
// from the last working set (as an RTI whose QP is all in the feedback phase). Factored (the
// default) factorises in prepare() and leaves feedback() the vectors.
void BM_SeedQuadWarm(benchmark::State& state) {
  using C = PerceptiveController<4, 0, 10, true>;
  auto cfg = seedConfig();
  cfg.rti.qp_start = QpStart::Warm;
  runLoop<C>(state, cfg, {}, hoverAt(1.0, 0.0, 1.0), hoverAt(0.0, 0.0, 1.0), 1500);
}

// The same with QpStart::Hot: prepare() solves the predictive QP (dx0 = 0) after factorising;
// feedback() starts from its working set (two QP solves per step, the working-set changes
// before the measurement).
void BM_SeedQuadHot(benchmark::State& state) {
  using C = PerceptiveController<4, 0, 10, true>;
  auto cfg = seedConfig();
  cfg.rti.qp_start = QpStart::Hot;
  runLoop<C>(state, cfg, {}, hoverAt(1.0, 0.0, 1.0), hoverAt(0.0, 0.0, 1.0), 1500);
}

// The same without the Riccati shortcut (RtiSettings::riccati_shortcut): every step condenses
// and solves the QP, as before session 23.
void BM_SeedQuadCondensed(benchmark::State& state) {
  using C = PerceptiveController<4, 0, 10, true>;
  auto cfg = seedConfig();
  cfg.rti.riccati_shortcut = false;
  runLoop<C>(state, cfg, {}, hoverAt(1.0, 0.0, 1.0), hoverAt(0.0, 0.0, 1.0), 1500);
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
PNMPC_LOOP_BENCHMARK(BM_SeedQuadWarm);
PNMPC_LOOP_BENCHMARK(BM_SeedQuadHot);
PNMPC_LOOP_BENCHMARK(BM_SeedQuadCondensed);
PNMPC_LOOP_BENCHMARK(BM_SeedParts);
