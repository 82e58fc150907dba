#include <gtest/gtest.h>

#include "pnmpc/model/presets.hpp"

namespace pnmpc {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

TEST(Allocation, QuadPresetEqualsClosedForm) {
  const GtmrParameters p = presets::quadrotorX();
  const Gtmr<4> quad(p);
  const double d = 0.2 / std::sqrt(2.0), c = 0.016;
  Eigen::Matrix<double, 3, 4> G_f, G_tau;
  G_f << 0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1;
  // tau = p_i x e_z - spin_i c e_z = [y_i, -x_i, -spin_i c]
  G_tau << d, d, -d, -d, -d, d, d, -d, -c, c, -c, c;
  EXPECT_LT((quad.allocationForce() - G_f).norm(), 1e-14);
  EXPECT_LT((quad.allocationMoment() - G_tau).norm(), 1e-14);
}

TEST(Allocation, RanksAreFourAndSix) {
  EXPECT_EQ(Gtmr<4>(presets::quadrotorX()).allocationRank(), 4);
  EXPECT_EQ(Gtmr<6>(presets::tiltedHexarotor()).allocationRank(), 6);
}

TEST(Allocation, ThrustAxisFollowsTiltAngles) {
  RotorGeometry r;
  r.position = Eigen::Vector3d(0.0, 0.3, 0.0);  // arm along +y_B
  r.alpha = 30.0 * kDeg;                        // about the arm: tilts towards +x_B
  EXPECT_LT((thrustAxis(r) - Eigen::Vector3d(std::sin(30 * kDeg), 0.0, std::cos(30 * kDeg))).norm(),
            1e-14);
  r.alpha = 0.0;
  r.beta = 20.0 * kDeg;  // about the arm's normal: tilts outwards along the arm
  EXPECT_LT((thrustAxis(r) - Eigen::Vector3d(0.0, std::sin(20 * kDeg), std::cos(20 * kDeg))).norm(),
            1e-14);
}

TEST(Hover, QuadHoversAtEqualThrusts) {
  const Gtmr<4> quad(presets::quadrotorX());
  Gtmr<4>::Thrusts gamma;
  ASSERT_TRUE(quad.hoverThrusts(quatIdentity(), gamma));
  const double expected = 1.3 * 9.81 / 4.0;
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(gamma(i), expected, 1e-12);
  const Gtmr<4>::State x = Gtmr<4>::makeState(Eigen::Vector3d(1, 2, 3), quatIdentity(),
                                              Gtmr<4>::Thrusts::Constant(expected));
  Gtmr<4>::State xdot;
  quad.dynamics(x, Gtmr<4>::Input::Zero(), xdot);
  EXPECT_LT(xdot.norm(), 1e-12);
}

TEST(Hover, QuadCannotHoverTilted) {
  const Gtmr<4> quad(presets::quadrotorX());
  Gtmr<4>::Thrusts gamma;
  EXPECT_FALSE(quad.hoverThrusts(quatExp(Eigen::Vector3d(10 * kDeg, 0, 0)), gamma));
}

TEST(Hover, HexaHoversAtTwentyDegreesRollWithinBounds) {
  const GtmrParameters p = presets::tiltedHexarotor();
  const Gtmr<6> hexa(p);
  for (double sign : {1.0, -1.0}) {
    const Quat q = quatExp(Eigen::Vector3d(sign * 20 * kDeg, 0, 0));
    Gtmr<6>::Thrusts gamma;
    ASSERT_TRUE(hexa.hoverThrusts(q, gamma));
    for (int i = 0; i < 6; ++i) {
      EXPECT_GT(gamma(i), p.limits.gamma_min[i]);
      EXPECT_LT(gamma(i), p.limits.gamma_max[i]);
    }
    Gtmr<6>::State x = Gtmr<6>::makeState(Eigen::Vector3d::Zero(), q, gamma);
    Gtmr<6>::State xdot;
    hexa.dynamics(x, Gtmr<6>::Input::Zero(), xdot);
    EXPECT_LT(xdot.segment<6>(Gtmr<6>::kV).norm(), 1e-10);
  }
}

}  // namespace
}  // namespace pnmpc
