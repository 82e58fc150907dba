// One RK4 shooting interval with forward sensitivities (A, B) for the quad and hexa presets.
#include <benchmark/benchmark.h>

#include <random>

#include "pnmpc/pnmpc.hpp"

namespace {

template <int N>
void BM_Rk4WithSensitivities(benchmark::State& state, pnmpc::GtmrParameters params) {
  using M = pnmpc::Gtmr<N>;
  const M model(params);
  const pnmpc::Rk4<M> rk4(model, 0.05, static_cast<int>(state.range(0)));
  typename M::Thrusts g;
  model.hoverThrusts(pnmpc::quatIdentity(), g);
  typename M::State x = M::makeState(Eigen::Vector3d(0.1, -0.2, 1.0),
                                     pnmpc::quatExp(Eigen::Vector3d(0.1, 0.05, 0.3)), g);
  x.template segment<3>(M::kW) << 0.3, -0.2, 0.1;
  const typename M::Input u = M::Input::Constant(0.5);
  typename M::State xn;
  typename pnmpc::Rk4<M>::MatrixA A;
  typename pnmpc::Rk4<M>::MatrixB B;
  for (auto _ : state) {
    benchmark::DoNotOptimize(x.data());
    rk4.integrate(x, u, xn, A, B);
    benchmark::DoNotOptimize(A.data());
    benchmark::DoNotOptimize(B.data());
    benchmark::ClobberMemory();
  }
}

template <int N>
void BM_Rk4StateOnly(benchmark::State& state, pnmpc::GtmrParameters params) {
  using M = pnmpc::Gtmr<N>;
  const M model(params);
  const pnmpc::Rk4<M> rk4(model, 0.05, 1);
  typename M::Thrusts g;
  model.hoverThrusts(pnmpc::quatIdentity(), g);
  const typename M::State x = M::makeState(Eigen::Vector3d::Zero(), pnmpc::quatIdentity(), g);
  typename M::State xn;
  for (auto _ : state) {
    benchmark::DoNotOptimize(x.data());
    rk4.integrate(x, M::Input::Constant(0.5), xn);
    benchmark::DoNotOptimize(xn.data());
  }
}

void BM_Rk4Sens_Quad(benchmark::State& s) {
  BM_Rk4WithSensitivities<4>(s, pnmpc::presets::quadrotorX());
}
void BM_Rk4Sens_Hexa(benchmark::State& s) {
  BM_Rk4WithSensitivities<6>(s, pnmpc::presets::tiltedHexarotor());
}
void BM_Rk4Plain_Quad(benchmark::State& s) { BM_Rk4StateOnly<4>(s, pnmpc::presets::quadrotorX()); }
void BM_Rk4Plain_Hexa(benchmark::State& s) {
  BM_Rk4StateOnly<6>(s, pnmpc::presets::tiltedHexarotor());
}

}  // namespace

BENCHMARK(BM_Rk4Sens_Quad)
    ->ArgName("substeps")
    ->Arg(1)
    ->Arg(2)
    ->Repetitions(9)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_Rk4Sens_Hexa)
    ->ArgName("substeps")
    ->Arg(1)
    ->Arg(2)
    ->Repetitions(9)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_Rk4Plain_Quad);
BENCHMARK(BM_Rk4Plain_Hexa);

BENCHMARK_MAIN();
