// Closed loop on the nominal model with perfect measurements (paper Sec. V-B and V-E).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "control/control_fixtures.hpp"
#include "pnmpc/control/controller.hpp"
#include "pnmpc/core/qp/active_set.hpp"
#include "support/alloc_counter.hpp"

namespace pnmpc {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct LoopResult {
  Eigen::Vector3d final_position;
  double final_yaw = 0.0;
  double final_speed = 0.0;
  double worst_fov[2] = {-1e9, -1e9};  // true max(|x/z| - tan a_h, |y/z| - tan a_v) per pair
  double worst_thrust_excess = -1e9;   // max(gamma - gamma_max, gamma_min - gamma)
  double worst_rate_excess = -1e9;     // max(u - u_max, u_min - u)
  int failures = 0;                    // steps without a new plan
  int softened = 0;                    // steps whose FoV rows had to be relaxed
};

constexpr double kMargin = 0.05;  // [rad] FoV safety margin of the controller's cameras
const Eigen::Vector3d kWall(6.0, 0.0, 1.0), kGround(0.0, 0.0, 0.0), kTarget(2.0, 0.0, 1.0);

std::vector<CameraConfig> cameras(double margin) {
  std::vector<CameraConfig> c = {test::frontCamera(), test::downCamera()};
  for (CameraConfig& cam : c) cam.fov_margin = margin;
  return c;
}

// Quad with a front and a down camera; wall marker ahead, ground marker below the start; the
// reference hovers 2 m ahead, where the down camera cannot see the ground marker at 1 m.
// Intervals of 0.1 s (2 s horizon): with 1 s the plans cannot see far enough to stop along the
// visibility boundary (docs/control.md).
LoopResult runHoverToHover(bool fov_rows) {
  using C = PerceptiveController<4, 2, 20>;
  C::Config cfg;
  cfg.vehicle = presets::quadrotorX();
  cfg.dt = 0.1;
  cfg.cameras = cameras(kMargin);
  cfg.pairs = {{0, fov_rows}, {1, fov_rows}};
  C ctrl(cfg);
  const std::vector<CameraConfig> true_cameras = cameras(0.0);
  const FieldOfView true_fov[2] = {Camera(true_cameras[0]).fov(), Camera(true_cameras[1]).fov()};
  const Gtmr<4>& model = ctrl.model();
  Gtmr<4>::Thrusts g;
  model.hoverThrusts(quatIdentity(), g);
  C::State x = Gtmr<4>::makeState(Eigen::Vector3d(0, 0, 1), quatIdentity(), g);
  ctrl.reset(x);
  ReferencePoint ref;
  ref.p = kTarget;
  for (int k = 0; k <= C::kHorizon; ++k) ctrl.setReference(k, ref);
  const Eigen::Vector3d markers[2] = {kWall, kGround};
  for (int j = 0; j < 2; ++j) ctrl.setFeatureWorld(j, markers[j]);
  const Rk4<Gtmr<4>> plant(model, 0.002, 1);
  const auto& lim = model.parameters().limits;
  LoopResult res;
  for (int step = 0; step < 5000; ++step) {  // 10 s at 500 Hz
    const Status s = ctrl.step(x);
    if (!planUpdated(s)) ++res.failures;
    if (ctrl.info().softened) ++res.softened;
    const C::Input u = ctrl.command();
    for (int i = 0; i < 4; ++i) {
      double lo, hi, dlo, dhi;
      lim.rateBounds(i, x(Gtmr<4>::kG + i), lo, hi, dlo, dhi);
      res.worst_rate_excess = std::max({res.worst_rate_excess, u(i) - hi, lo - u(i)});
    }
    C::State xn;
    plant.integrate(x, u, xn);
    x = xn;
    const Eigen::Matrix3d R = quatToRotation(x.segment<4>(Gtmr<4>::kQ));
    for (int j = 0; j < 2; ++j) {
      const Eigen::Vector3d s_true =
          featureInCamera(ctrl.ocp().pairExtrinsics(j), x.segment<3>(0), R, markers[j]);
      res.worst_fov[j] = std::max(res.worst_fov[j], true_fov[j].violation(s_true));
    }
    for (int i = 0; i < 4; ++i) {
      const double gi = x(Gtmr<4>::kG + i);
      res.worst_thrust_excess =
          std::max({res.worst_thrust_excess, gi - lim.gamma_max[i], lim.gamma_min[i] - gi});
    }
  }
  res.final_position = x.segment<3>(0);
  res.final_yaw = quatLog(x.segment<4>(Gtmr<4>::kQ)).z();
  res.final_speed = x.segment<3>(Gtmr<4>::kV).norm();
  return res;
}

struct Hover {
  Eigen::Vector3d p;
  double yaw = 0.0;
  double cost = std::numeric_limits<double>::infinity();
};

// The nearest hover to the reference that keeps both markers inside the controller's (margin-
// tightened) FoVs, in the controller's own cost: min 30 |p - p_r|^2 + yaw^2 over level hovers.
// For a fixed yaw the FoV rows are linear in p, so each yaw is a 3-variable QP (solved by the
// certified QP solver); the yaw is scanned on a 0.05 degree grid on the side of y_side.
Hover nearestVisibleHover(double y_side) {
  const GtmrWeights w;
  const std::vector<CameraConfig> cams = cameras(kMargin);
  const Eigen::Vector3d markers[2] = {kWall, kGround};
  Hover best;
  qp::ActiveSetQp<> qp(3, 8);  // the compiled solver (pnmpc_qp_prebuilt)
  const double inf = std::numeric_limits<double>::infinity();
  for (double yaw_deg = 0.0; yaw_deg <= 60.0; yaw_deg += 0.05) {
    const double yaw = (y_side < 0 ? 1.0 : -1.0) * yaw_deg * kDeg;
    const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    Eigen::Matrix<double, 8, 3> A;
    Eigen::Matrix<double, 8, 1> lbA = Eigen::Matrix<double, 8, 1>::Constant(-inf), ubA;
    for (int j = 0; j < 2; ++j) {
      // s = M (p_M - p) - R_BC' p_BC with M = R_BC' R', linear in p.
      const Camera cam(cams[j]);
      const Eigen::Matrix3d M = cams[j].extrinsics.R_BC.transpose() * R.transpose();
      const Eigen::Vector3d s0 =
          M * markers[j] - cams[j].extrinsics.R_BC.transpose() * cams[j].extrinsics.p_BC;
      FieldOfView::Rows r0;
      FieldOfView::RowsJacobian J;
      cam.fov().rows(s0, r0, &J);
      A.middleRows<4>(4 * j) = -J * M;  // rows(s0 - M p) = r0 - J M p <= 0
      ubA.segment<4>(4 * j) = -r0;
    }
    const Eigen::Matrix3d H = w.position.asDiagonal();
    const Eigen::Vector3d h = -H * kTarget;
    const Eigen::Vector3d lb = Eigen::Vector3d::Constant(-inf), ub = Eigen::Vector3d::Constant(inf);
    if (qp.solve(H, h, A, lb, ub, lbA, ubA) != qp::QpStatus::Optimal) continue;
    const Eigen::Vector3d p = qp.primal();
    const double cost = (p - kTarget).dot(H * (p - kTarget)) + w.attitude.z() * yaw * yaw;
    if (cost < best.cost) best = {p, yaw, cost};
  }
  return best;
}

TEST(ClosedLoop, QuadKeepsBothFeaturesVisibleOnAnInfeasibleHoverToHover) {
  const LoopResult r = runHoverToHover(true);
  EXPECT_LE(r.worst_fov[0], 0.0) << "front camera / wall marker";
  EXPECT_LE(r.worst_fov[1], 0.0) << "down camera / ground marker";
  EXPECT_LE(r.worst_thrust_excess, 1e-9);
  EXPECT_LE(r.worst_rate_excess, 1e-9);
  EXPECT_EQ(r.failures, 0);
  EXPECT_EQ(r.softened, 0);
  EXPECT_LT(r.final_speed, 1e-3) << "at rest after 10 s";
  // The problem is mirror-symmetric in y: compare with the optimum on the side it chose.
  const Hover h = nearestVisibleHover(r.final_position.y());
  ASSERT_TRUE(std::isfinite(h.cost));
  std::printf(
      "final (%.3f %.3f %.3f) yaw %.2f deg; nearest visible hover (%.3f %.3f %.3f) yaw %.2f "
      "deg; worst true FoV %.4f %.4f\n",
      r.final_position.x(), r.final_position.y(), r.final_position.z(), r.final_yaw / kDeg, h.p.x(),
      h.p.y(), h.p.z(), h.yaw / kDeg, r.worst_fov[0], r.worst_fov[1]);
  EXPECT_GT((kTarget - h.p).norm(), 0.5) << "the reference itself must be invisible";
  EXPECT_LT((r.final_position - h.p).norm(), 0.1)
      << "final " << r.final_position.transpose() << " nearest visible hover " << h.p.transpose();
  EXPECT_LT(std::abs(r.final_yaw - h.yaw), 3.0 * kDeg)
      << "final yaw " << r.final_yaw / kDeg << " deg, optimum " << h.yaw / kDeg << " deg";
}

TEST(ClosedLoop, WithoutFovRowsTheSameRunLosesVisibility) {
  const LoopResult r = runHoverToHover(false);
  EXPECT_GT(r.worst_fov[1], 0.1) << "the ground marker should leave the down camera's view";
  EXPECT_LT((r.final_position - kTarget).norm(), 0.1);
}

TEST(ClosedLoop, TiltedHexaHoldsATiltedHoverWithThrustBoundsActive) {
  using C = PerceptiveController<6, 0, 20>;
  C::Config cfg;
  cfg.vehicle = presets::tiltedHexarotor();
  cfg.dt = 0.05;
  C ctrl(cfg);
  const Gtmr<6>& model = ctrl.model();
  Gtmr<6>::Thrusts g;
  model.hoverThrusts(quatIdentity(), g);
  C::State x = Gtmr<6>::makeState(Eigen::Vector3d(0, 0, 1), quatIdentity(), g);
  ctrl.reset(x);
  ReferencePoint ref;
  ref.p = Eigen::Vector3d(0.0, 0.0, 1.0);
  ref.q = quatExp(Eigen::Vector3d(30.0 * kDeg, 0.0, 0.0));  // more than the bounds allow
  for (int k = 0; k <= C::kHorizon; ++k) ctrl.setReference(k, ref);
  const Rk4<Gtmr<6>> plant(model, 0.002, 1);
  const auto& lim = model.parameters().limits;
  double worst_excess = -1e9;
  int failures = 0;
  for (int step = 0; step < 2500; ++step) {
    if (!planUpdated(ctrl.step(x))) ++failures;
    C::State xn;
    plant.integrate(x, ctrl.command(), xn);
    x = xn;
    for (int i = 0; i < 6; ++i)
      worst_excess = std::max({worst_excess, x(Gtmr<6>::kG + i) - lim.gamma_max[i],
                               lim.gamma_min[i] - x(Gtmr<6>::kG + i)});
  }
  const double roll = quatLog(x.segment<4>(Gtmr<6>::kQ)).x();
  EXPECT_GT(roll, 20.0 * kDeg) << "roll " << roll / kDeg << " deg";
  EXPECT_LT((x.segment<3>(0) - ref.p).norm(), 0.05) << "position held while tilted";
  EXPECT_LE(worst_excess, 1e-9);
  EXPECT_GT(worst_excess, -1e-3) << "some thrust bound is active";
  EXPECT_EQ(failures, 0);
}

// Two controllers of one configuration, one with the Riccati steps (the default) and one
// condensing every step, both reset to a level hover at (0, 0, 1).
template <class C>
struct RiccatiAndCondensed {
  explicit RiccatiAndCondensed(const typename C::Config& cfg) : ric(cfg), cond(condensed(cfg)) {
    typename C::Model::Thrusts g;
    ric.model().hoverThrusts(quatIdentity(), g);
    x = C::Model::makeState(Eigen::Vector3d(0, 0, 1), quatIdentity(), g);
    ric.reset(x);
    cond.reset(x);
  }
  static typename C::Config condensed(typename C::Config cfg) {
    cfg.rti.riccati_shortcut = false;
    return cfg;
  }
  // Steps both controllers at x, keeps the largest |u_ric - u_cond|_inf / (1 + |u_cond|_inf)
  // in `worst`, and moves x on with the condensing controller's command. False when either
  // step updates no plan.
  bool step(const Rk4<typename C::Model>& plant) {
    if (!planUpdated(ric.step(x)) || !planUpdated(cond.step(x))) return false;
    const typename C::Input u = cond.command();
    worst = std::max(worst, (ric.command() - u).template lpNorm<Eigen::Infinity>() /
                                (1.0 + u.template lpNorm<Eigen::Infinity>()));
    typename C::State xn;
    plant.integrate(x, u, xn);
    x = xn;
    return true;
  }
  C ric, cond;
  typename C::State x;
  double worst = 0.0;
};

// The Riccati shortcut (RtiSettings::riccati_shortcut, the default) against condensing every
// step: the quad with both pairs holding a hover near the start (nothing active: Riccati steps),
// then flying the hover-to-hover (thrust-rate bounds and FoV rows active: Riccati steps that
// hold the working set, fallbacks where it changes more than they may change it, condensed steps
// where it is over the cap: most of them here, with FoV rows active along the horizon). Both
// controllers see the same plant state, driven by the condensing one; their commands agree to
// round-off on every step.
TEST(ClosedLoop, TheRiccatiShortcutGivesTheCondensedCommands) {
  using C = PerceptiveController<4, 2, 20>;
  C::Config cfg;
  cfg.vehicle = presets::quadrotorX();
  cfg.dt = 0.1;
  cfg.cameras = cameras(kMargin);
  cfg.pairs = {{0}, {1}};
  RiccatiAndCondensed<C> pair(cfg);
  C &ric = pair.ric, &cond = pair.cond;
  const Eigen::Vector3d markers[2] = {kWall, kGround};
  for (int j = 0; j < 2; ++j) {
    ric.setFeatureWorld(j, markers[j]);
    cond.setFeatureWorld(j, markers[j]);
  }
  const Rk4<Gtmr<4>> plant(ric.model(), 0.002, 1);
  int riccati = 0, held = 0, fallback = 0, active = 0;
  for (int step = 0; step < 2500; ++step) {
    ReferencePoint ref;
    ref.p = step < 1000 ? Eigen::Vector3d(0.2, 0.1, 1.1) : kTarget;
    for (int k = 0; k <= C::kHorizon; ++k) {
      ric.setReference(k, ref);
      cond.setReference(k, ref);
    }
    ASSERT_TRUE(pair.step(plant)) << step;
    const RtiInfo& info = ric.info().rti;
    riccati += info.riccati_step;
    held += info.riccati_step && (info.riccati_rows > 0 || info.riccati_changes > 0);
    fallback += info.riccati_fallback;
    active += cond.solver().core().hardWorkingSetEmpty() ? 0 : 1;
  }
  const double worst = pair.worst;
  EXPECT_GT(riccati, 500);
  EXPECT_GT(fallback, 0);
  EXPECT_GT(active, 500);
  EXPECT_LT(worst, 1e-6);
  std::printf(
      "2,500 steps: %d Riccati steps (%d holding a working set), %d fallbacks, %d with "
      "constraints active; commands within %.1e (relative) of condensing every step\n",
      riccati, held, fallback, active, worst);
}

// The same for the tilted hexa's tilted hover, whose thrust bounds are active along the horizon:
// most of its steps are Riccati steps that hold those bounds as a working set (the sweeps over
// the thrust rows of [A B], Gtmr::kIntegratedInputs), against condensing every step.
TEST(ClosedLoop, HeldWorkingSetsGiveTheCondensedCommands) {
  using C = PerceptiveController<6, 0, 20>;
  C::Config cfg;
  cfg.vehicle = presets::tiltedHexarotor();
  cfg.dt = 0.05;
  RiccatiAndCondensed<C> pair(cfg);
  C &ric = pair.ric, &cond = pair.cond;
  ReferencePoint ref;
  ref.p = Eigen::Vector3d(0.0, 0.0, 1.0);
  ref.q = quatExp(Eigen::Vector3d(30.0 * kDeg, 0.0, 0.0));
  for (int k = 0; k <= C::kHorizon; ++k) {
    ric.setReference(k, ref);
    cond.setReference(k, ref);
  }
  const Rk4<Gtmr<6>> plant(ric.model(), 0.002, 1);
  int held = 0, rows = 0;
  for (int step = 0; step < 1500; ++step) {
    ASSERT_TRUE(pair.step(plant)) << step;
    const RtiInfo& info = ric.info().rti;
    if (info.riccati_step && info.riccati_rows > 0) {
      ++held;
      rows = std::max(rows, info.riccati_rows);
    }
  }
  const double worst = pair.worst;
  EXPECT_GT(held, 300);
  EXPECT_LT(worst, 1e-6);
  std::printf(
      "1,500 steps: %d Riccati steps holding working sets of up to %d entries; commands within "
      "%.1e (relative) of condensing every step\n",
      held, rows, worst);
}

TEST(ClosedLoop, PrepareAndFeedbackAllocateNothing) {
  if (!test::allocationCountingAvailable()) GTEST_SKIP() << "allocation counting unavailable";
  using C = PerceptiveController<4, 2, 20>;
  C::Config cfg;
  cfg.vehicle = presets::quadrotorX();
  cfg.cameras = {test::frontCamera(), test::downCamera()};
  cfg.pairs = {{0}, {1}};
  cfg.rti.riccati_max_rows = 16;  // the jump below then also has steps over the cap (condensed)
  C ctrl(cfg);
  Gtmr<4>::Thrusts g;
  ctrl.model().hoverThrusts(quatIdentity(), g);
  C::State x = Gtmr<4>::makeState(Eigen::Vector3d(0, 0, 1), quatIdentity(), g);
  ctrl.reset(x);
  ReferencePoint ref;
  ref.p = Eigen::Vector3d(0.5, 0.2, 1.1);
  ctrl.setFeatureWorld(0, Eigen::Vector3d(6.0, 0.0, 1.0));
  ctrl.setFeatureWorld(1, Eigen::Vector3d::Zero());
  ctrl.step(x);  // first step outside the count: caches warm
  test::AllocationCounter counter;
  int riccati = 0, held = 0, condensed = 0;
  for (int step = 0; step < 50; ++step) {
    if (step == 30) ref.p = Eigen::Vector3d(3.0, -1.0, 2.0);  // a jump: many rows active
    for (int k = 0; k <= C::kHorizon; ++k) ctrl.setReference(k, ref);
    ctrl.setFeatureFromCamera(1, Eigen::Vector3d(0.0, 0.0, 0.95), x);
    ctrl.prepare();
    x(0) += 1e-3;
    ctrl.feedback(x);
    const RtiInfo& info = ctrl.info().rti;
    riccati += info.riccati_step;
    held += info.riccati_step && (info.riccati_rows > 0 || info.riccati_changes > 0);
    condensed += info.prepare_riccati ? 0 : 1;
  }
  EXPECT_EQ(counter.count(), 0);
  EXPECT_GT(riccati, 0) << "the count should cover Riccati steps";
  EXPECT_GT(held, 0) << "with working sets held";
  EXPECT_GT(condensed, 0) << "and condensed ones";
}

}  // namespace
}  // namespace pnmpc
