// Quadrotor with 1 and 2 camera-feature pairs, N = 10.
#include "bench_loop.hpp"

namespace pnmpc::bench {
namespace {

template <int P, int N>
void BM_QuadPairs(benchmark::State& state) {
  using C = PerceptiveController<4, P, N>;
  typename C::Config cfg;
  cfg.vehicle = presets::quadrotorX();
  cfg.dt = N == 10 ? 0.1 : 0.05;
  cfg.cameras = {test::frontCamera(), test::downCamera()};
  cfg.pairs.clear();
  for (int j = 0; j < P; ++j) cfg.pairs.push_back({j == 0 ? 1 : 0});
  runLoop<C>(state, cfg, {Eigen::Vector3d::Zero(), Eigen::Vector3d(6, 0, 1)},
             hoverAt(2.0, 0.0, 1.0), hoverAt(0.0, 0.0, 1.0), 1500);
}

}  // namespace
}  // namespace pnmpc::bench

using namespace pnmpc::bench;
#define PNMPC_LOOP_BENCHMARK(fn) \
  BENCHMARK(fn)->UseManualTime()->Iterations(6000)->Unit(benchmark::kMicrosecond)

PNMPC_LOOP_BENCHMARK(BM_QuadPairs<1, 10>);
PNMPC_LOOP_BENCHMARK(BM_QuadPairs<2, 10>);
