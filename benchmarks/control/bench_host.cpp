// The host's own timing floor: a constant computation, timed per repetition exactly as the loop
// benchmarks time a control step. Its median is the work; whatever lies above it in p95, p99
// and max is the host (interrupts, the hypervisor taking the CPU), not the controller. A loop
// benchmark's p99 cannot be read without it: on a host that is interrupted every millisecond for
// about 15 µs, a step of 25 µs of work is hit in about 2.5 % of its repetitions, and its p99 is
// then the median plus the interruption whatever the controller does.
//
// BM_HostJitter/<us>: the same chain of dependent FMAs every repetition, its length calibrated
// once so that its median is about <us> microseconds (pick the step median of the configuration
// to compare). Counters: work_p50_us .. work_max_us (as the loops' step_*), hit_percent (the share
// of repetitions more than 5 µs over the median), hits_per_ms (per millisecond of the run) and
// excess_mean_us (what a hit repetition took over the median, on average).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "bench_loop.hpp"

namespace pnmpc::bench {
namespace {

// n dependent multiply-adds: the compiler cannot shorten the chain, and nothing touches memory.
double chain(long n, double x) {
  for (long i = 0; i < n; ++i) x = x * 1.0000001 + 1e-9;
  return x;
}

double timedChain(long n, double& sink) {
  const auto a = Clock::now();
  sink = chain(n, sink);
  benchmark::DoNotOptimize(sink);
  return us(a, Clock::now());
}

void BM_HostJitter(benchmark::State& state) {
  const double target_us = double(state.range(0));
  double sink = 1.0;
  // Calibration: the median of 201 runs of a chain of known length, scaled.
  const long probe = 10000;
  std::vector<double> t;
  t.reserve(1 << 16);
  for (int i = 0; i < 201; ++i) t.push_back(timedChain(probe, sink));
  std::nth_element(t.begin(), t.begin() + 100, t.end());
  const long n = std::max(1L, long(double(probe) * target_us / std::max(t[100], 1e-3)));
  t.clear();
  const auto start = Clock::now();
  for (auto _ : state) {
    const double dt = timedChain(n, sink);
    state.SetIterationTime(dt * 1e-6);
    t.push_back(dt);
  }
  const double run_ms = us(start, Clock::now()) * 1e-3;
  reportPercentiles(state, t, "work");  // sorts t
  const double median = percentileOfSorted(t, 0.5);
  int hits = 0;
  double excess = 0.0;
  for (double v : t)
    if (v > median + 5.0) {
      ++hits;
      excess += v - median;
    }
  state.counters["hit_percent"] = 100.0 * hits / double(std::max<std::size_t>(1, t.size()));
  state.counters["hits_per_ms"] = hits / std::max(run_ms, 1e-3);
  state.counters["excess_mean_us"] = hits > 0 ? excess / hits : 0.0;
}

}  // namespace
}  // namespace pnmpc::bench

using namespace pnmpc::bench;

BENCHMARK(BM_HostJitter)
    ->Arg(13)
    ->Arg(25)
    ->Arg(90)
    ->UseManualTime()
    ->Iterations(20000)
    ->Unit(benchmark::kMicrosecond);
