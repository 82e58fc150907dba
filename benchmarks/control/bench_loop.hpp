// The 500 Hz loop harness: prepare(), feedback() and the whole step of the perceptive
// controller, each measured per step along a real closed-loop trajectory (the plant is
// integrated between steps, outside the timed region), with median, p95, p99 and max reported
// as counters. Each configuration lives in its own translation unit (bench_*.cpp).
#pragma once

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

#include "../bench_timing.hpp"
#include "control/control_fixtures.hpp"
#include "pnmpc/control/controller.hpp"

/// Registers a loop benchmark: one iteration is one control step, timed manually.
#define PNMPC_LOOP_BENCHMARK(fn) \
  BENCHMARK(fn)->UseManualTime()->Iterations(6000)->Unit(benchmark::kMicrosecond)

namespace pnmpc::bench {

using Clock = std::chrono::steady_clock;

inline double us(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

/// q-quantile of sorted, non-empty samples.
inline double percentileOfSorted(const std::vector<double>& t, double q) {
  return t[static_cast<std::size_t>(q * double(t.size() - 1))];
}

/// Sorts t and reports its median, p95, p99 and max as `<prefix>_p50_us` etc.
inline void reportPercentiles(benchmark::State& state, std::vector<double>& t, const char* prefix) {
  if (t.empty()) return;
  std::sort(t.begin(), t.end());
  const std::string p(prefix);
  state.counters[p + "_p50_us"] = percentileOfSorted(t, 0.5);
  state.counters[p + "_p95_us"] = percentileOfSorted(t, 0.95);
  state.counters[p + "_p99_us"] = percentileOfSorted(t, 0.99);
  state.counters[p + "_max_us"] = t.back();
}

/// PNMPC_LOOP_CSV=path writes one line per step of a loop benchmark (step, step_us, kind: r a
/// Riccati step, f a fallback, q a QP step) to path, for scripts/plot_loops.py; select one loop
/// with --benchmark_filter (each loop rewrites the file). Called after the loop, outside the
/// timed region.
inline void writeLoopCsv(const std::vector<double>& ts, const std::vector<char>& kind) {
  const char* path = std::getenv("PNMPC_LOOP_CSV");
  if (path == nullptr) return;
  if (std::FILE* f = std::fopen(path, "w")) {
    std::fprintf(f, "step,step_us,kind\n");
    for (std::size_t i = 0; i < ts.size(); ++i) std::fprintf(f, "%zu,%.3f,%c\n", i, ts[i], kind[i]);
    std::fclose(f);
  }
}

/// The start of every loop benchmark: at rest in hover at (0, 0, 1), level, the controller
/// reset there and given the features' world positions. Returns that state.
template <class C>
typename C::State startInHover(C& ctrl, const std::vector<Eigen::Vector3d>& markers) {
  using M = typename C::Model;
  typename M::Thrusts g;
  ctrl.model().hoverThrusts(quatIdentity(), g);
  const typename C::State x = M::makeState(Eigen::Vector3d(0, 0, 1), quatIdentity(), g);
  ctrl.reset(x);
  for (int j = 0; j < C::kNumPairs; ++j) ctrl.setFeatureWorld(j, markers[j]);
  return x;
}

// The paper's hover-to-hover with perception (quad) or a tilted hover (hexa), restarted every
// `period` steps so the loop keeps visiting transients, active FoV rows and thrust bounds.
template <class C>
void runLoop(benchmark::State& state, const typename C::Config& cfg,
             const std::vector<Eigen::Vector3d>& markers, const ReferencePoint& ref_a,
             const ReferencePoint& ref_b, int period) {
  using M = typename C::Model;
  C ctrl(cfg);
  typename C::State x = startInHover(ctrl, markers);
  const Rk4<M> plant(ctrl.model(), 0.002, 1);
  std::vector<double> tp, tf, ts, ts_riccati, ts_held, ts_qp;
  // Per step: 'r' Riccati step with nothing active, 'a' one with a working set, 'f' fallback,
  // 'q' QP step.
  std::vector<char> kind;
  kind.reserve(1 << 16);
  tp.reserve(1 << 16);
  tf.reserve(1 << 16);
  ts.reserve(1 << 16);
  ts_riccati.reserve(1 << 16);
  ts_held.reserve(1 << 16);
  ts_qp.reserve(1 << 16);
  long step = 0, active = 0, with_active = 0;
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
    // auto (a dependent type): scripts/ab.sh compiles this header against older libraries.
    const auto& rti = ctrl.info().rti;
    (rti.riccati_step ? ts_riccati : ts_qp).push_back(us(t0, t2));
    const bool held = rti.riccati_step && (rti.riccati_rows > 0 || rti.riccati_changes > 0);
    if (held) ts_held.push_back(us(t0, t2));
    kind.push_back(held ? 'a' : rti.riccati_step ? 'r' : rti.riccati_fallback ? 'f' : 'q');
    failures += planUpdated(s) ? 0 : 1;
    // Constraints in play: the hard QP's final working set (bounds and rows).
    const auto& ws = ctrl.solver().core().qp().workingSet();
    const long n_active = long((ws.array() != 0).count());
    active += n_active;
    with_active += n_active > 0 ? 1 : 0;
    typename C::State xn;
    plant.integrate(x, ctrl.command(), xn);
    x = xn;
    ++step;
  }
  writeLoopCsv(ts, kind);
  reportPercentiles(state, tp, "prepare");
  reportPercentiles(state, tf, "feedback");
  reportPercentiles(state, ts, "step");
  // The steps by kind: Riccati steps (those among them that held a working set), and those
  // that solved the QP (condensed, or fallbacks).
  reportPercentiles(state, ts_riccati, "riccati_step");
  reportPercentiles(state, ts_held, "riccati_held_step");
  reportPercentiles(state, ts_qp, "qp_step");
  state.counters["qp_iter_mean"] = static_cast<double>(qp_iterations) / std::max(1L, step);
  state.counters["active_mean"] = static_cast<double>(active) / std::max(1L, step);
  state.counters["active_step_percent"] =
      100.0 * static_cast<double>(with_active) / static_cast<double>(std::max(1L, step));
  // Steps that were the Riccati step (no QP; those that held a working set), and those whose
  // Riccati step failed its check (condensed and solved in feedback()).
  const double fallbacks = double(std::count(kind.begin(), kind.end(), 'f'));
  state.counters["riccati_step_percent"] =
      100.0 * static_cast<double>(ts_riccati.size()) / static_cast<double>(std::max(1L, step));
  state.counters["riccati_held_percent"] =
      100.0 * static_cast<double>(ts_held.size()) / static_cast<double>(std::max(1L, step));
  state.counters["riccati_fallback_percent"] =
      100.0 * fallbacks / static_cast<double>(std::max(1L, step));
  state.counters["failures"] = failures;
}

// Per-part timing of prepare() at the controller's real linearisation points: the loop of
// runLoop, and after each prepare() the parts are re-run on copies (timed on their own):
// linearize(), the Riccati recursion (RtiSettings::riccati_shortcut's prepare() after a step
// with nothing active), condense(), the QP's factor() (QpStart::Factored's QP part of
// prepare(), the default) and the predictive QP (QpStart::Hot's), both from the working set the
// real QP started from. The iteration time is linearize + condense + factor.
template <class C>
void runParts(benchmark::State& state, const typename C::Config& cfg,
              const std::vector<Eigen::Vector3d>& markers, const ReferencePoint& ref_a,
              const ReferencePoint& ref_b, int period) {
  using M = typename C::Model;
  using Core = typename C::Solver::Core;
  using Cond = typename Core::Cond;
  C ctrl(cfg);
  typename C::State x = startInHover(ctrl, markers);
  const Rk4<M> plant(ctrl.model(), 0.002, 1);
  const Core& core = ctrl.solver().core();
  auto cond = std::make_unique<Cond>();
  auto qp = std::make_unique<typename Core::HardQp>(core.qp());
  auto qf = std::make_unique<typename Core::HardQp>(core.qp());
  std::vector<typename Core::Param> ps(C::kHorizon + 1);
  std::vector<double> tl, tr, tc, tq, tfac, tp, tf;
  long step = 0;
  for (auto _ : state) {
    const ReferencePoint& ref = (step / period) % 2 == 0 ? ref_a : ref_b;
    for (int k = 0; k <= C::kHorizon; ++k) ctrl.setReference(k, ref);
    *qp = core.qp();  // the working set the QP of prepare() starts from
    *qf = core.qp();
    const auto t0 = Clock::now();
    ctrl.prepare();
    const auto t1 = Clock::now();
    for (int k = 0; k <= C::kHorizon; ++k) ps[k] = core.parameter(k);
    const auto a = Clock::now();
    cond->linearize(core.problem(), core.integrator(), core.states(), core.inputs(), ps,
                    core.settings().regularisation);
    const auto b = Clock::now();
    cond->riccati();  // leaves P_k in K_k: condense() recomputes K
    const auto br = Clock::now();
    cond->condense();
    const auto c = Clock::now();
    qf->declareRows(cond->row_length.data());
    qf->factor(cond->H, cond->h0, cond->A, core.lbu(), core.ubu(), cond->lbA0, cond->ubA0);
    const auto d = Clock::now();
    qp->declareRows(cond->row_length.data());
    qp->solve(cond->H, cond->h0, cond->A, core.lbu(), core.ubu(), cond->lbA0, cond->ubA0);
    const auto e = Clock::now();
    tl.push_back(us(a, b));
    tr.push_back(us(b, br));
    tc.push_back(us(br, c));
    tfac.push_back(us(c, d));
    tq.push_back(us(d, e));
    tp.push_back(us(t0, t1));
    const auto t2 = Clock::now();
    ctrl.feedback(x);
    tf.push_back(us(t2, Clock::now()));
    state.SetIterationTime(std::chrono::duration<double>((b - a) + (d - br)).count());
    typename C::State xn;
    plant.integrate(x, ctrl.command(), xn);
    x = xn;
    ++step;
  }
  reportPercentiles(state, tl, "linearize");
  reportPercentiles(state, tr, "riccati");
  reportPercentiles(state, tc, "condense");
  reportPercentiles(state, tfac, "qp_factor");
  reportPercentiles(state, tq, "pred_qp");
  reportPercentiles(state, tp, "prepare");
  reportPercentiles(state, tf, "feedback");
}

inline ReferencePoint hoverAt(double x, double y, double z, double roll = 0.0) {
  ReferencePoint r;
  r.p = Eigen::Vector3d(x, y, z);
  r.q = quatExp(Eigen::Vector3d(roll, 0.0, 0.0));
  return r;
}

/// Quadrotor, front and down cameras, P pairs, horizon N: hover-to-hover past the visibility
/// limit of the ground marker and back.
template <int P, int N>
typename PerceptiveController<4, P, N>::Config quadConfig() {
  typename PerceptiveController<4, P, N>::Config cfg;
  cfg.vehicle = presets::quadrotorX();
  cfg.dt = N == 10 ? 0.1 : 0.05;
  cfg.cameras = {test::frontCamera(), test::downCamera()};
  cfg.pairs.clear();
  for (int j = 0; j < P; ++j) cfg.pairs.push_back({j == 0 ? 1 : 0});
  return cfg;
}

/// The seed-size configuration of the public code behind the paper: plus quad, 1.23 kg, arm
/// 0.23 m, J = diag(0.015, 0.015, 0.007), no camera, N = 10 x 0.1 s, one RK4 step, thrust in
/// [0.166, 6.5] N with rotor-speed-dependent rate bounds (run on 1 m position steps).
inline PerceptiveController<4, 0, 10, true>::Config seedConfig() {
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
  PerceptiveController<4, 0, 10, true>::Config cfg;
  cfg.vehicle = p;
  cfg.dt = 0.1;
  cfg.substeps = 1;
  cfg.weights.position = Eigen::Vector3d(30, 30, 10);
  cfg.weights.velocity = cfg.weights.attitude = cfg.weights.angular_velocity =
      Eigen::Vector3d::Ones();
  cfg.weights.acceleration = cfg.weights.angular_acceleration = Eigen::Vector3d::Constant(1e-4);
  return cfg;
}

/// Tilted hexarotor, front and down cameras, three pairs (the down camera sees two markers),
/// horizon N: a tilted hover (0.35 rad of roll) and back.
template <int N>
typename PerceptiveController<6, 3, N>::Config hexaConfig() {
  typename PerceptiveController<6, 3, N>::Config cfg;
  cfg.vehicle = presets::tiltedHexarotor();
  cfg.dt = N == 10 ? 0.1 : 0.05;
  cfg.cameras = {test::frontCamera(), test::downCamera()};
  cfg.pairs = {{1}, {0}, {1}};
  return cfg;
}
inline const std::vector<Eigen::Vector3d>& hexaMarkers() {
  static const std::vector<Eigen::Vector3d> m = {Eigen::Vector3d::Zero(), Eigen::Vector3d(6, 0, 1),
                                                 Eigen::Vector3d(0.3, 0.2, 0)};
  return m;
}
inline const std::vector<Eigen::Vector3d>& quadMarkers() {
  static const std::vector<Eigen::Vector3d> m = {Eigen::Vector3d::Zero(), Eigen::Vector3d(6, 0, 1)};
  return m;
}

template <int P, int N>
void BM_QuadPairs(benchmark::State& state, QpStart start = RtiSettings{}.qp_start,
                  bool riccati = true) {
  using C = PerceptiveController<4, P, N>;
  typename C::Config cfg = quadConfig<P, N>();
  cfg.rti.qp_start = start;
  cfg.rti.riccati_shortcut = riccati;
  runLoop<C>(state, cfg, quadMarkers(), hoverAt(2.0, 0.0, 1.0), hoverAt(0.0, 0.0, 1.0), 1500);
}

/// Parts of prepare() (see runParts) for the quadrotor of BM_QuadPairs.
template <int P, int N>
void BM_QuadParts(benchmark::State& state) {
  using C = PerceptiveController<4, P, N>;
  const typename C::Config cfg = quadConfig<P, N>();
  runParts<C>(state, cfg, quadMarkers(), hoverAt(2.0, 0.0, 1.0), hoverAt(0.0, 0.0, 1.0), 1500);
}
}  // namespace pnmpc::bench
