// The 500 Hz loop: prepare(), feedback() and the whole step of the perceptive controller, each
// measured per step along a real closed-loop trajectory (the plant is integrated between
// steps, outside the timed region), with median, p95, p99 and max reported as counters.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "control/control_fixtures.hpp"
#include "pnmpc/control/controller.hpp"

namespace {

using namespace pnmpc;
using Clock = std::chrono::steady_clock;

double us(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

void reportPercentiles(benchmark::State& state, std::vector<double>& t, const char* prefix) {
  if (t.empty()) return;
  std::sort(t.begin(), t.end());
  auto at = [&](double q) { return t[static_cast<std::size_t>(q * (t.size() - 1))]; };
  const std::string p(prefix);
  state.counters[p + "_p50_us"] = at(0.5);
  state.counters[p + "_p95_us"] = at(0.95);
  state.counters[p + "_p99_us"] = at(0.99);
  state.counters[p + "_max_us"] = t.back();
}

// The paper's hover-to-hover with perception (quad) or a tilted hover (hexa), restarted every
// `period` steps so the loop keeps visiting transients, active FoV rows and thrust bounds.
template <class C>
void runLoop(benchmark::State& state, const typename C::Config& cfg,
             const std::vector<Eigen::Vector3d>& markers, const ReferencePoint& ref_a,
             const ReferencePoint& ref_b, int period) {
  using M = typename C::Model;
  C ctrl(cfg);
  typename M::Thrusts g;
  ctrl.model().hoverThrusts(quatIdentity(), g);
  const typename C::State x_start = M::makeState(Eigen::Vector3d(0, 0, 1), quatIdentity(), g);
  typename C::State x = x_start;
  ctrl.reset(x);
  for (int j = 0; j < C::kNumPairs; ++j) ctrl.setFeatureWorld(j, markers[j]);
  const Rk4<M> plant(ctrl.model(), 0.002, 1);
  std::vector<double> tp, tf, ts;
  tp.reserve(1 << 16);
  tf.reserve(1 << 16);
  ts.reserve(1 << 16);
  long step = 0;
  int qp_iterations = 0, failures = 0;
  for (auto _ : state) {
    const ReferencePoint& ref = (step / period) % 2 == 0 ? ref_a : ref_b;
    for (int k = 0; k <= C::kHorizon; ++k) ctrl.setReference(k, ref);
    const auto t0 = Clock::now();
    ctrl.prepare();
    const auto t1 = Clock::now();
    const Status s = ctrl.feedback(x);
    const auto t2 = Clock::now();
    state.SetIterationTime(std::chrono::duration<double>(t2 - t0).count());
    tp.push_back(us(t0, t1));
    tf.push_back(us(t1, t2));
    ts.push_back(us(t0, t2));
    qp_iterations += ctrl.info().qp_iterations;
    failures += planUpdated(s) ? 0 : 1;
    typename C::State xn;
    plant.integrate(x, ctrl.command(), xn);
    x = xn;
    ++step;
  }
  reportPercentiles(state, tp, "prepare");
  reportPercentiles(state, tf, "feedback");
  reportPercentiles(state, ts, "step");
  state.counters["qp_iter_mean"] = static_cast<double>(qp_iterations) / std::max(1L, step);
  state.counters["failures"] = failures;
}

ReferencePoint hoverAt(double x, double y, double z, double roll = 0.0) {
  ReferencePoint r;
  r.p = Eigen::Vector3d(x, y, z);
  r.q = quatExp(Eigen::Vector3d(roll, 0.0, 0.0));
  return r;
}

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

template <int N>
void BM_HexaThreePairs(benchmark::State& state) {
  using C = PerceptiveController<6, 3, N>;
  typename C::Config cfg;
  cfg.vehicle = presets::tiltedHexarotor();
  cfg.dt = N == 10 ? 0.1 : 0.05;
  cfg.cameras = {test::frontCamera(), test::downCamera()};
  cfg.pairs = {{1}, {0}, {1}};
  runLoop<C>(state, cfg,
             {Eigen::Vector3d::Zero(), Eigen::Vector3d(6, 0, 1), Eigen::Vector3d(0.3, 0.2, 0)},
             hoverAt(0.3, 0.0, 1.0, 0.35), hoverAt(0.0, 0.0, 1.0), 1500);
}

// The seed-size configuration of the public code behind the paper: plus quad, 1.23 kg, arm
// 0.23 m, J = diag(0.015, 0.015, 0.007), no camera, N = 10 x 0.1 s, one RK4 step, thrust in
// [0.166, 6.5] N with rotor-speed-dependent rate bounds; 1 m position steps.
GtmrParameters seedQuad() {
  GtmrParameters p;
  p.mass = 1.23;
  p.inertia = Eigen::Vector3d(0.015, 0.015, 0.007).asDiagonal();
  const double xs[4] = {0.23, 0.0, -0.23, 0.0}, ys[4] = {0.0, 0.23, 0.0, -0.23};
  for (int i = 0; i < 4; ++i) {
    RotorGeometry r;
    r.position = Eigen::Vector3d(xs[i], ys[i], 0.0);
    r.spin = i % 2 == 0 ? 1 : -1;
    r.drag_to_thrust = 0.016;
    p.rotors.push_back(r);
  }
  p.limits = presets::uniformLimits(4, 0.166, 6.5, -40.0, 40.0);
  p.limits.rate_kind = RateBoundKind::Motor;
  p.limits.motors.assign(4, presets::typicalMotor());
  return p;
}

void BM_SeedQuad(benchmark::State& state) {
  using C = PerceptiveController<4, 0, 10, true>;
  C::Config cfg;
  cfg.vehicle = seedQuad();
  cfg.dt = 0.1;
  cfg.substeps = 1;
  cfg.weights.position = Eigen::Vector3d(30, 30, 10);
  cfg.weights.velocity = cfg.weights.attitude = cfg.weights.angular_velocity =
      Eigen::Vector3d::Ones();
  cfg.weights.acceleration = cfg.weights.angular_acceleration = Eigen::Vector3d::Constant(1e-4);
  runLoop<C>(state, cfg, {}, hoverAt(1.0, 0.0, 1.0), hoverAt(0.0, 0.0, 1.0), 1500);
}

}  // namespace

#define PNMPC_LOOP_BENCHMARK(fn) \
  BENCHMARK(fn)->UseManualTime()->Iterations(6000)->Unit(benchmark::kMicrosecond)

PNMPC_LOOP_BENCHMARK(BM_SeedQuad);
PNMPC_LOOP_BENCHMARK(BM_QuadPairs<1, 10>);
PNMPC_LOOP_BENCHMARK(BM_QuadPairs<2, 10>);
PNMPC_LOOP_BENCHMARK(BM_QuadPairs<1, 20>);
PNMPC_LOOP_BENCHMARK(BM_QuadPairs<2, 20>);
PNMPC_LOOP_BENCHMARK(BM_HexaThreePairs<10>);
PNMPC_LOOP_BENCHMARK(BM_HexaThreePairs<20>);

BENCHMARK_MAIN();
