// Benchmark of the active-set QP on the condensed-MPC sequence ../shared/qpseq/ts2ms: 500 QPs in
// closed-loop order, each solution checked against Uref (1e-6). Two modes:
//   Hot:  vectors only change, factorisation reused (solveHot);
//   Rti:  H and A re-passed and re-factorised every QP, working set warm-started (solve).
// Each benchmark iteration solves the whole sequence; every QP is timed with steady_clock (wall)
// and with the thread CPU clock, and the counters report per-QP median, p99, max (µs) of both and
// iteration statistics (median, p99, max).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "../bench_timing.hpp"
#include "pnmpc/core/qp/active_set.hpp"
#include "pnmpc/core/qp/qp_sequence.hpp"

namespace {

using pnmpc::qp::QpSequence;
using Solver = pnmpc::qp::ActiveSetQp<80, 240>;

const QpSequence* sequence() {
  static QpSequence seq;
  static bool loaded = false, tried = false;
  if (!tried) {
    tried = true;
    std::string error;
    loaded = pnmpc::qp::readQpSequence(std::string(PNMPC_SHARED_DIR) + "/qpseq/ts2ms", seq, &error);
    if (!loaded) std::fprintf(stderr, "qp benchmark: %s\n", error.c_str());
  }
  return loaded ? &seq : nullptr;
}

using pnmpc::bench::threadCpuUs;

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const std::size_t k = std::min(v.size() - 1, std::size_t(p * double(v.size() - 1) + 0.5));
  return v[k];
}

void runSequence(benchmark::State& state, bool hot) {
  const QpSequence* seq = sequence();
  if (!seq || seq->H.rows() != 80 || seq->A.rows() != 240) {
    state.SkipWithError("qpseq/ts2ms not found (set PNMPC_SHARED_DIR)");
    return;
  }
  auto solver = std::make_unique<Solver>();  // large fixed-size object: keep it off the stack
  const Solver::SquareMatrix H = seq->H;
  const Solver::RowMatrix A = seq->A;
  const Solver::Vector lb = seq->lb, ub = seq->ub;
  const std::size_t nqp = seq->qps.size();
  std::vector<Solver::Vector> g(nqp);
  std::vector<Solver::RowVector> lbA(nqp), ubA(nqp);
  for (std::size_t i = 0; i < nqp; ++i) {
    g[i] = seq->qps[i].g;
    lbA[i] = seq->qps[i].lbA;
    ubA[i] = seq->qps[i].ubA;
  }
  std::vector<double> times, cpu_times;
  std::vector<int> iters;
  times.reserve(nqp * 64);
  cpu_times.reserve(nqp * 64);
  iters.reserve(nqp * 64);
  double worst_err = 0;
  int failures = 0;
  for (auto _ : state) {
    solver->resetWorkingSet();
    for (std::size_t i = 0; i < nqp; ++i) {
      const double c0 = threadCpuUs();
      const auto t0 = std::chrono::steady_clock::now();
      pnmpc::qp::QpStatus st;
      if (hot && i > 0) {
        st = solver->solveHot(g[i], lb, ub, lbA[i], ubA[i]);
      } else {
        st = solver->solve(H, g[i], A, lb, ub, lbA[i], ubA[i]);
      }
      const auto t1 = std::chrono::steady_clock::now();
      cpu_times.push_back(threadCpuUs() - c0);
      benchmark::DoNotOptimize(solver->primal().data());
      times.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      iters.push_back(solver->info().iterations);
      const double err = (solver->primal() - seq->qps[i].Uref).lpNorm<Eigen::Infinity>() /
                         std::max(1.0, seq->qps[i].Uref.lpNorm<Eigen::Infinity>());
      worst_err = std::max(worst_err, err);
      if (st != pnmpc::qp::QpStatus::Optimal || !(err <= 1e-6)) ++failures;
    }
  }
  if (failures > 0) {
    state.SkipWithError(("solutions differ from Uref (worst " + std::to_string(worst_err) +
                         ", failures " + std::to_string(failures) + ")")
                            .c_str());
    return;
  }
  std::vector<double> it_d(iters.begin(), iters.end());
  state.counters["qps"] = double(nqp);
  state.counters["median_us"] = percentile(times, 0.5);
  state.counters["p99_us"] = percentile(times, 0.99);
  state.counters["max_us"] = *std::max_element(times.begin(), times.end());
  state.counters["cpu_median_us"] = percentile(cpu_times, 0.5);
  state.counters["cpu_p99_us"] = percentile(cpu_times, 0.99);
  state.counters["cpu_max_us"] = *std::max_element(cpu_times.begin(), cpu_times.end());
  state.counters["iter_median"] = percentile(it_d, 0.5);
  state.counters["iter_p99"] = percentile(it_d, 0.99);
  state.counters["iter_max"] = *std::max_element(it_d.begin(), it_d.end());
  state.counters["worst_err"] = worst_err;
}

void BM_QpSequenceHot(benchmark::State& state) { runSequence(state, true); }
void BM_QpSequenceRti(benchmark::State& state) { runSequence(state, false); }

BENCHMARK(BM_QpSequenceHot)->Unit(benchmark::kMillisecond)->Iterations(20);
BENCHMARK(BM_QpSequenceRti)->Unit(benchmark::kMillisecond)->Iterations(20);

}  // namespace

BENCHMARK_MAIN();
