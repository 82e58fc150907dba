// prepare() and feedback() of the RTI driver on the unicycle toy problem (tests/core/unicycle.hpp)
// at N = 10, 20, 40, in closed loop with a plant that differs from the model (finer RK4,
// fixed-seed state noise), restarted every 60 samples so that constraints keep switching.
// Counters: median and 99th percentile of each phase from the solver's own timers (µs), and the
// median feedback QP iterations. The benchmark time itself is one whole step.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <random>
#include <vector>

#include "core/unicycle.hpp"
#include "pnmpc/core/rti.hpp"

namespace {

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

template <int N>
void BM_RtiStep(benchmark::State& state) {
  using Problem = pnmpc::test::UnicycleProblem<N>;
  using Model = pnmpc::test::Unicycle;
  const Problem prob;
  pnmpc::RtiSettings s;
  s.qp_start = static_cast<pnmpc::QpStart>(state.range(0));
  pnmpc::RtiSolver<Problem> rti(prob, s);
  for (int k = 0; k <= N; ++k)
    rti.setParameter(k, Problem::param(3.0, 0.0, 0.0, 0.0, 1.5, 0.05, 0.5));
  const Model::State start = Model::makeState(0, 0, 0, 0);
  rti.initialize(start, Model::Input::Zero());
  const pnmpc::Rk4<Model> plant(prob.model(), prob.dt(), 4);
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 1e-3);
  Model::State x = start;
  std::vector<double> tp, tf, it;
  tp.reserve(1 << 20);
  tf.reserve(1 << 20);
  it.reserve(1 << 20);
  int step = 0;
  for (auto _ : state) {
    rti.prepare();
    Model::Input u;
    rti.feedback(x, u);
    benchmark::DoNotOptimize(u);
    state.PauseTiming();
    tp.push_back(rti.info().prepare_time_us);
    tf.push_back(rti.info().feedback_time_us);
    it.push_back(rti.info().qp_iterations);
    Model::State xn;
    plant.integrate(x, u, xn);
    for (int i = 0; i < 5; ++i)
      if (i != 2 && i != 3) xn(i) += noise(rng);
    x = xn;
    if (++step % 60 == 0) {
      x = start;
      rti.initialize(start, Model::Input::Zero());
    }
    state.ResumeTiming();
  }
  state.counters["prepare_p50_us"] = quantile(tp, 0.5);
  state.counters["prepare_p99_us"] = quantile(tp, 0.99);
  state.counters["feedback_p50_us"] = quantile(tf, 0.5);
  state.counters["feedback_p99_us"] = quantile(tf, 0.99);
  state.counters["qp_iter_p50"] = quantile(it, 0.5);
}

// Argument: 0 = hot start (QP factorised in prepare), 1 = warm, 2 = cold.
BENCHMARK_TEMPLATE(BM_RtiStep, 10)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_RtiStep, 20)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_RtiStep, 40)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
