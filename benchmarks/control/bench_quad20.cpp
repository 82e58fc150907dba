// Quadrotor with 1 and 2 camera-feature pairs, N = 20; and the worst step of a long closed loop.
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "bench_loop.hpp"

using namespace pnmpc::bench;

void BM_QuadPairs_1_20(benchmark::State& s) { BM_QuadPairs<1, 20>(s); }
PNMPC_LOOP_BENCHMARK(BM_QuadPairs_1_20);
void BM_QuadPairs_2_20(benchmark::State& s) { BM_QuadPairs<2, 20>(s); }
PNMPC_LOOP_BENCHMARK(BM_QuadPairs_2_20);
// With QpStart::Hot: prepare() also solves the predictive QP.
void BM_QuadHot_2_20(benchmark::State& s) { BM_QuadPairs<2, 20>(s, pnmpc::QpStart::Hot); }
PNMPC_LOOP_BENCHMARK(BM_QuadHot_2_20);
// Without the Riccati shortcut: every step condenses.
void BM_QuadCondensed_2_20(benchmark::State& s) {
  BM_QuadPairs<2, 20>(s, pnmpc::RtiSettings{}.qp_start, false);
}
PNMPC_LOOP_BENCHMARK(BM_QuadCondensed_2_20);
void BM_QuadParts_2_20(benchmark::State& s) { BM_QuadParts<2, 20>(s); }
PNMPC_LOOP_BENCHMARK(BM_QuadParts_2_20);

namespace {

using pnmpc::Fallback;
using pnmpc::ReferencePoint;
using pnmpc::Status;
constexpr double kPi = 3.14159265358979323846;

// The reference of the worst-step run: a new hover waypoint every 2-4 s. 60 % are near the start
// (both markers in view), 40 % 1.5-2.5 m away along x or y, past the ground marker's visibility
// limit at 1 m altitude (like hoverAt(2, 0, 1)); 30 % of all also yaw by up to +-90 deg, which
// the front camera's 39 deg half-angle on the wall marker does not allow either.
struct WaypointSchedule {
  std::mt19937 rng{8};  // issue 8
  std::uniform_real_distribution<double> u01{0.0, 1.0};
  std::uniform_int_distribution<long> period{1000, 2000};  // steps of 2 ms: 2-4 s

  ReferencePoint next() {
    auto u = [&](double a, double b) { return a + (b - a) * u01(rng); };
    Eigen::Vector3d p;
    if (u01(rng) < 0.6) {
      p = Eigen::Vector3d(u(-0.4, 0.4), u(-0.5, 0.5), u(0.9, 1.3));
    } else {
      const double d = (u01(rng) < 0.5 ? -1.0 : 1.0) * u(1.5, 2.5);
      p = u01(rng) < 0.5 ? Eigen::Vector3d(d, u(-0.3, 0.3), 1.0)
                         : Eigen::Vector3d(u(-0.3, 0.3), d, 1.0);
    }
    ReferencePoint r = hoverAt(p.x(), p.y(), p.z());
    if (u01(rng) < 0.3) r.q = pnmpc::quatExp(Eigen::Vector3d(0.0, 0.0, u(-0.5, 0.5) * kPi));
    return r;
  }
};

// reportPercentiles plus the p99.9 and the count of steps over 1 ms.
void reportTail(benchmark::State& state, std::vector<double> t, const std::string& p) {
  reportPercentiles(state, t, p.c_str());
  state.counters[p + "_p999_us"] = percentileOfSorted(t, 0.999);
  state.counters[p + "_over_1ms"] = double(t.end() - std::upper_bound(t.begin(), t.end(), 1000.0));
}

}  // namespace

// Worst step over 5 minutes of simulated flight (issue 8, as the paper's Fig. 7): the quad of
// BM_QuadPairs_2_20 at 500 Hz, 150,000 steps of prepare() + feedback() (timed, wall and thread
// CPU), the nominal plant integrated between them (untimed), one benchmark iteration.
// Arg: the QP time budget in µs (0: none; the iteration cap is the default 200 either way).
// PNMPC_WORST_CSV=path writes one line per step (budgeted runs: path with "_budget<us>" before
// the extension) for scripts/plot_timing.py.
void BM_WorstStep_2_20(benchmark::State& state) {
  using C = pnmpc::PerceptiveController<4, 2, 20>;
  using M = C::Model;
  constexpr long kSteps = 150000;
  C::Config cfg = quadConfig<2, 20>();
  cfg.qp_time_budget_us = double(state.range(0));
  const std::vector<Eigen::Vector3d> markers = {Eigen::Vector3d::Zero(), Eigen::Vector3d(6, 0, 1)};
  auto ctrl = std::make_unique<C>(cfg);
  C::State x = startInHover(*ctrl, markers);
  const pnmpc::Rk4<M> plant(ctrl->model(), 0.002, 1);

  std::vector<double> wall(kSteps), cpu(kSteps);
  std::vector<int> qp_iter(kSteps);
  std::vector<Status> status(kSteps);
  WaypointSchedule schedule;
  long switches = 0, no_plan = 0, softened = 0, capped = 0, rejected = 0, hover = 0;
  long riccati = 0, fallbacks = 0;
  int max_qp = 0, max_prepare_qp = 0, max_feedback_qp = 0;
  double fov_max = -1e300;
  long fov_violated = 0;
  for (auto _ : state) {
    long next_switch = 0;
    double timed = 0.0;
    for (long i = 0; i < kSteps; ++i) {
      if (i == next_switch) {
        const ReferencePoint r = schedule.next();
        for (int k = 0; k <= C::kHorizon; ++k) ctrl->setReference(k, r);
        next_switch += schedule.period(schedule.rng);
        ++switches;
      }
      const double c0 = threadCpuUs();
      const auto t0 = Clock::now();
      ctrl->prepare();
      const Status s = ctrl->feedback(x);
      const auto t1 = Clock::now();
      cpu[i] = threadCpuUs() - c0;
      wall[i] = us(t0, t1);
      timed += wall[i];
      const pnmpc::ControllerInfo& info = ctrl->info();
      status[i] = s;
      qp_iter[i] = info.qp_iterations;
      max_qp = std::max(max_qp, info.qp_iterations);
      max_prepare_qp = std::max(max_prepare_qp, info.rti.prepare_qp_iterations);
      max_feedback_qp = std::max(max_feedback_qp, info.rti.qp_iterations);
      no_plan += planUpdated(s) ? 0 : 1;
      softened += s == Status::SolvedSoftened ? 1 : 0;
      capped += s == Status::QpIterationLimit ? 1 : 0;
      rejected += s == Status::QpIterationRejected ? 1 : 0;
      hover += info.fallback == Fallback::Hover ? 1 : 0;
      riccati += info.rti.riccati_step ? 1 : 0;
      fallbacks += info.rti.riccati_fallback ? 1 : 0;
      C::State xn;
      plant.integrate(x, ctrl->command(), xn);
      x = xn;
      // True FoV violation of the plant state (<= 0: the marker is inside the pyramid (5)).
      const Eigen::Matrix3d R = pnmpc::quatToRotation(x.segment<4>(M::kQ));
      double v = -1e300;
      for (int j = 0; j < C::kNumPairs; ++j) {
        const Eigen::Vector3d sj = pnmpc::featureInCamera(ctrl->ocp().pairExtrinsics(j),
                                                          x.segment<3>(M::kP), R, markers[j]);
        v = std::max(v, ctrl->ocp().pairFov(j).violation(sj));
      }
      fov_max = std::max(fov_max, v);
      fov_violated += v > 0.0 ? 1 : 0;
    }
    state.SetIterationTime(timed * 1e-6);
  }
  if (!x.allFinite()) {
    state.SkipWithError("the closed loop diverged");
    return;
  }
  if (const char* path = std::getenv("PNMPC_WORST_CSV")) {
    std::string file(path);
    if (state.range(0) > 0) {
      const std::size_t dot = file.rfind('.');
      const std::string tag = "_budget" + std::to_string(state.range(0));
      file = dot == std::string::npos ? file + tag : file.insert(dot, tag);
    }
    if (std::FILE* f = std::fopen(file.c_str(), "w")) {
      std::fprintf(f, "step,wall_us,cpu_us,qp_iterations,status\n");
      for (long i = 0; i < kSteps; ++i)
        std::fprintf(f, "%ld,%.3f,%.3f,%d,%s\n", i, wall[i], cpu[i], qp_iter[i],
                     pnmpc::toString(status[i]));
      std::fclose(f);
    }
  }
  state.counters["steps"] = double(kSteps);
  state.counters["waypoints"] = double(switches);
  reportTail(state, wall, "wall");
  reportTail(state, cpu, "cpu");
  state.counters["qp_iter_max"] = max_qp;
  state.counters["prepare_qp_iter_max"] = max_prepare_qp;
  state.counters["feedback_qp_iter_max"] = max_feedback_qp;
  state.counters["no_plan"] = double(no_plan);
  state.counters["softened"] = double(softened);
  state.counters["capped"] = double(capped);
  state.counters["capped_rejected"] = double(rejected);
  state.counters["hover"] = double(hover);
  state.counters["riccati_steps"] = double(riccati);
  state.counters["riccati_fallbacks"] = double(fallbacks);
  state.counters["fov_max_violation"] = fov_max;
  state.counters["fov_violated_steps"] = double(fov_violated);
}
BENCHMARK(BM_WorstStep_2_20)
    ->Arg(0)
    ->Arg(250)
    ->UseManualTime()
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
