// Closed loop on the nominal model with perfect measurements (paper Sec. V-B and V-E).
#include <gtest/gtest.h>

#include <cmath>

#include "control/control_fixtures.hpp"
#include "pnmpc/control/controller.hpp"
#include "support/alloc_counter.hpp"

namespace pnmpc {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

struct LoopResult {
  Eigen::Vector3d final_position;
  double worst_fov[2] = {-1e9, -1e9};  // true max(|x/z| - tan a_h, |y/z| - tan a_v) per pair
  double worst_thrust_excess = -1e9;   // max(gamma - gamma_max, gamma_min - gamma)
  double worst_rate_excess = -1e9;     // max(u - u_max, u_min - u)
  int failures = 0;                    // steps without a new plan
};

// Quad with a front and a down camera; wall marker ahead, ground marker below the start; the
// reference hovers 2 m ahead, where the down camera cannot see the ground marker at 1 m.
LoopResult runHoverToHover(bool fov_rows) {
  using C = PerceptiveController<4, 2, 20>;
  C::Config cfg;
  cfg.vehicle = presets::quadrotorX();
  cfg.dt = 0.05;
  cfg.cameras = {test::frontCamera(), test::downCamera()};
  cfg.pairs = {{0, fov_rows}, {1, fov_rows}};
  C ctrl(cfg);
  const Gtmr<4>& model = ctrl.model();
  Gtmr<4>::Thrusts g;
  model.hoverThrusts(quatIdentity(), g);
  C::State x = Gtmr<4>::makeState(Eigen::Vector3d(0, 0, 1), quatIdentity(), g);
  ctrl.reset(x);
  ReferencePoint ref;
  ref.p = Eigen::Vector3d(2.0, 0.0, 1.0);
  for (int k = 0; k <= C::kHorizon; ++k) ctrl.setReference(k, ref);
  const Eigen::Vector3d markers[2] = {Eigen::Vector3d(6.0, 0.0, 1.0), Eigen::Vector3d::Zero()};
  for (int j = 0; j < 2; ++j) ctrl.setFeatureWorld(j, markers[j]);
  const Rk4<Gtmr<4>> plant(model, 0.002, 1);
  const auto& lim = model.parameters().limits;
  LoopResult res;
  for (int step = 0; step < 3000; ++step) {  // 6 s at 500 Hz
    const Status s = ctrl.step(x);
    if (!planUpdated(s)) ++res.failures;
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
      res.worst_fov[j] = std::max(res.worst_fov[j], ctrl.ocp().pairFov(j).violation(s_true));
    }
    for (int i = 0; i < 4; ++i) {
      const double gi = x(Gtmr<4>::kG + i);
      res.worst_thrust_excess =
          std::max({res.worst_thrust_excess, gi - lim.gamma_max[i], lim.gamma_min[i] - gi});
    }
  }
  res.final_position = x.segment<3>(0);
  return res;
}

TEST(ClosedLoop, QuadKeepsBothFeaturesVisibleOnAnInfeasibleHoverToHover) {
  const LoopResult r = runHoverToHover(true);
  EXPECT_LE(r.worst_fov[0], 0.0) << "front camera / wall marker";
  EXPECT_LE(r.worst_fov[1], 0.0) << "down camera / ground marker";
  EXPECT_LE(r.worst_thrust_excess, 1e-9);
  EXPECT_LE(r.worst_rate_excess, 1e-9);
  EXPECT_EQ(r.failures, 0);
  // Nearest point to (2, 0, 1) from which the down camera still sees the marker: the visible
  // half-plane is x <= tan(a_v) (z - 0.05) (camera 5 cm below the centre), whose projection of
  // (2, 1) along the normal (1, -tan a_v) is (0.949, 1.631).
  const double t = 240.0 / 400.0;
  const double gap = 2.0 - t * (1.0 - 0.05);
  const Eigen::Vector3d expected(2.0 - gap / (1 + t * t), 0.0, 1.0 + t * gap / (1 + t * t));
  EXPECT_LT((r.final_position - expected).norm(), 0.1)
      << "final " << r.final_position.transpose() << " expected " << expected.transpose();
}

TEST(ClosedLoop, WithoutFovRowsTheSameRunLosesVisibility) {
  const LoopResult r = runHoverToHover(false);
  EXPECT_GT(r.worst_fov[1], 0.1) << "the ground marker should leave the down camera's view";
  EXPECT_LT((r.final_position - Eigen::Vector3d(2.0, 0.0, 1.0)).norm(), 0.1);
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

TEST(ClosedLoop, PrepareAndFeedbackAllocateNothing) {
  if (!test::allocationCountingAvailable()) GTEST_SKIP() << "allocation counting unavailable";
  using C = PerceptiveController<4, 2, 20>;
  C::Config cfg;
  cfg.vehicle = presets::quadrotorX();
  cfg.cameras = {test::frontCamera(), test::downCamera()};
  cfg.pairs = {{0}, {1}};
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
  for (int step = 0; step < 50; ++step) {
    for (int k = 0; k <= C::kHorizon; ++k) ctrl.setReference(k, ref);
    ctrl.setFeatureFromCamera(1, Eigen::Vector3d(0.0, 0.0, 0.95), x);
    ctrl.prepare();
    x(0) += 1e-3;
    ctrl.feedback(x);
  }
  EXPECT_EQ(counter.count(), 0);
}

}  // namespace
}  // namespace pnmpc
