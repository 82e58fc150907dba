// Reference generators: minimum-jerk endpoints and continuity, p -> v -> a and q -> omega by
// central differences.
#include <gtest/gtest.h>

#include "pnmpc/sim/reference.hpp"

namespace pnmpc::sim {
namespace {

WaypointReference threePoints() {
  Waypoint a, b, c;
  a.t = 1.0;
  a.p = Eigen::Vector3d(0.0, 0.0, 1.0);
  b.t = 3.0;
  b.p = Eigen::Vector3d(1.0, 2.0, 1.5);
  b.rpy = Eigen::Vector3d(0.3, -0.2, 0.8);
  c.t = 4.5;
  c.p = Eigen::Vector3d(-1.0, 0.0, 1.0);
  return WaypointReference({a, b, c});
}

TEST(Reference, MinimumJerkBlendHasRestEndpoints) {
  double s, ds, dds;
  minimumJerk(0.0, s, ds, dds);
  EXPECT_DOUBLE_EQ(s, 0.0);
  EXPECT_DOUBLE_EQ(ds, 0.0);
  EXPECT_DOUBLE_EQ(dds, 0.0);
  minimumJerk(1.0, s, ds, dds);
  EXPECT_DOUBLE_EQ(s, 1.0);
  EXPECT_NEAR(ds, 0.0, 1e-12);
  EXPECT_NEAR(dds, 0.0, 1e-12);
  minimumJerk(0.5, s, ds, dds);
  EXPECT_DOUBLE_EQ(s, 0.5);
  EXPECT_DOUBLE_EQ(ds, 1.875);  // peak velocity of the quintic
}

TEST(Reference, WaypointsAreReachedAtRest) {
  const WaypointReference r = threePoints();
  for (const Waypoint& w : r.waypoints()) {
    const ReferenceSample s = r.sample(w.t);
    EXPECT_LT((s.p - w.p).norm(), 1e-12);
    EXPECT_LT(s.v.norm(), 1e-12);
    EXPECT_LT(s.a.norm(), 1e-9);
    EXPECT_LT(s.omega.norm(), 1e-9);
    EXPECT_LT(quatLog(quatMultiply(quatConjugate(quatFromRpy(w.rpy)), s.q)).norm(), 1e-12);
  }
  // Held before the first and after the last.
  EXPECT_LT((r.sample(-5.0).p - r.waypoints().front().p).norm(), 1e-15);
  EXPECT_LT((r.sample(50.0).p - r.waypoints().back().p).norm(), 1e-15);
}

TEST(Reference, DerivativesMatchCentralDifferencesAndAreContinuous) {
  const WaypointReference r = threePoints();
  const double h = 1e-5;
  for (double t = 0.5; t < 5.0; t += 0.0731) {
    const ReferenceSample s = r.sample(t), sp = r.sample(t + h), sm = r.sample(t - h);
    EXPECT_LT(((sp.p - sm.p) / (2 * h) - s.v).norm(), 1e-6) << t;
    EXPECT_LT(((sp.v - sm.v) / (2 * h) - s.a).norm(), 1e-5) << t;
    // omega (body) from the quaternion: q(t+h) = q(t-h) Exp(2 h omega)
    const Eigen::Vector3d w_fd = quatLog(quatMultiply(quatConjugate(sm.q), sp.q)) / (2 * h);
    EXPECT_LT((w_fd - s.omega).norm(), 1e-5) << t;
    EXPECT_LT(((sp.omega - sm.omega) / (2 * h) - s.omega_dot).norm(), 1e-4) << t;
  }
  // Continuity across the interior waypoint (C2 in position).
  const ReferenceSample a = r.sample(3.0 - 1e-9), b = r.sample(3.0 + 1e-9);
  EXPECT_LT((a.p - b.p).norm(), 1e-8);
  EXPECT_LT((a.v - b.v).norm(), 1e-7);
  EXPECT_LT((a.a - b.a).norm(), 1e-6);
}

TEST(Reference, CircleDerivatives) {
  const CircleReference c(Eigen::Vector3d(1.0, 2.0, 1.0), 0.7, 5.0, 0.3, 0.4);
  const double h = 1e-5;
  for (double t = 0.0; t < 6.0; t += 0.37) {
    const ReferenceSample s = c.sample(t), sp = c.sample(t + h), sm = c.sample(t - h);
    EXPECT_NEAR((s.p - Eigen::Vector3d(1.0, 2.0, 1.0)).norm(), 0.7, 1e-12);
    EXPECT_LT(((sp.p - sm.p) / (2 * h) - s.v).norm(), 1e-6);
    EXPECT_LT(((sp.v - sm.v) / (2 * h) - s.a).norm(), 1e-5);
  }
  EXPECT_NEAR(yawOf(c.sample(0.0).q), 0.4, 1e-12);
}

TEST(Reference, TrackMarkerExtrapolatesTheTarget) {
  TrackMarkerReference r(Eigen::Vector3d(0.0, 0.0, 1.0));
  EXPECT_FALSE(r.hasTarget());
  r.setTarget(2.0, Eigen::Vector3d(1.0, 0.0, 0.0), Eigen::Vector3d(0.5, 0.0, 0.0), 0.7);
  const ReferenceSample s = r.sample(3.0);
  EXPECT_LT((s.p - Eigen::Vector3d(1.5, 0.0, 1.0)).norm(), 1e-12);
  EXPECT_LT((s.v - Eigen::Vector3d(0.5, 0.0, 0.0)).norm(), 1e-12);
  EXPECT_NEAR(yawOf(s.q), 0.7, 1e-12);
}

TEST(Reference, InvalidWaypointsThrowNamingTheField) {
  Waypoint a, b;
  a.t = b.t = 1.0;
  try {
    WaypointReference r({a, b});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("reference.waypoints[1].t"), std::string::npos);
  }
  EXPECT_THROW(WaypointReference({}), std::invalid_argument);
}

}  // namespace
}  // namespace pnmpc::sim
