// The true plant: same dynamics as Gtmr, hover equilibrium, saturation and its record, wind.
#include <gtest/gtest.h>

#include "pnmpc/model/presets.hpp"
#include "pnmpc/sim/hover_thrusts.hpp"
#include "pnmpc/sim/plant.hpp"
#include "pnmpc/sim/reference.hpp"

namespace pnmpc::sim {
namespace {

TEST(Plant, DerivativeMatchesTheGtmrModelWithUnitEfficiency) {
  const GtmrParameters p = presets::tiltedHexarotor();
  const Gtmr<6> model(p);
  const Plant plant(p, std::vector<double>(6, 1.0), 1e-3);
  Gtmr<6>::State x;
  x << 0.1, -0.2, 1.0, quatFromRpy(Eigen::Vector3d(0.2, -0.1, 0.5)), 0.3, -0.1, 0.2, 0.5, -0.4, 0.3,
      3.0, 4.0, 5.0, 3.5, 4.5, 2.5;
  Gtmr<6>::Input u;
  u << 1.0, -2.0, 3.0, -4.0, 5.0, -6.0;
  Gtmr<6>::State xdot;
  model.dynamics(x, u, xdot);
  Eigen::VectorXd xd;
  plant.derivative(0.0, x, u, xd);
  EXPECT_LT((xd - xdot).norm(), 1e-12);
}

TEST(Plant, EfficiencyScalesTheForce) {
  const GtmrParameters p = presets::quadrotorX();
  const Plant full(p, std::vector<double>(4, 1.0), 1e-3),
      weak(p, std::vector<double>(4, 0.5), 1e-3);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(17), u = Eigen::VectorXd::Zero(4), a, b;
  x(3) = 1.0;
  x.tail(4).setConstant(3.0);
  full.derivative(0.0, x, u, a);
  weak.derivative(0.0, x, u, b);
  EXPECT_NEAR(a(9) + 9.81, 2.0 * (b(9) + 9.81), 1e-12);
}

void expectHoverStaysPut(const GtmrParameters& p, const Eigen::Vector3d& rpy,
                         const std::vector<double>& eta) {
  Plant plant(p, eta, 5e-4);
  const Quat q = quatFromRpy(rpy);
  const int n = static_cast<int>(p.rotors.size());
  Eigen::VectorXd x(13 + n);
  x << 0.0, 0.0, 1.0, q, Eigen::VectorXd::Zero(6), hoverThrusts(p, eta, q);
  plant.reset(x);
  for (int k = 0; k < 500; ++k) plant.advance(Eigen::VectorXd::Zero(n), 0.002);  // 1 s
  EXPECT_NEAR(plant.time(), 1.0, 1e-9);
  EXPECT_LT((plant.state().head<3>() - Eigen::Vector3d(0.0, 0.0, 1.0)).norm(), 1e-9);
  EXPECT_LT(plant.state().segment<6>(7).norm(), 1e-9);
  EXPECT_EQ(plant.violation().thrust, 0.0);
  EXPECT_EQ(plant.violation().rate, 0.0);
}

TEST(Plant, ExactHoverThrustsHoldTheVehicleStill) {
  expectHoverStaysPut(presets::quadrotorX(), Eigen::Vector3d(0.0, 0.0, 0.4),
                      {1.0, 0.97, 1.0, 1.02});
  // The tilted hexarotor hovers with 20 degrees of roll.
  expectHoverStaysPut(presets::tiltedHexarotor(),
                      Eigen::Vector3d(20.0 * 3.14159265 / 180, 0.0, 0.0),
                      std::vector<double>(6, 1.0));
}

TEST(Plant, SaturatesAndRecordsViolationsOfTheTrueBounds) {
  const GtmrParameters p = presets::quadrotorX();  // thrust [0.2, 7.5] N, rate [-40, 40] N/s
  Plant plant(p, std::vector<double>(4, 1.0), 1e-3);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(17);
  x(3) = 1.0;
  x.tail(4).setConstant(7.4);
  plant.reset(x);
  Eigen::VectorXd u(4);
  u << 100.0, 0.0, 0.0, -30.0;
  plant.advance(u, 0.01);
  EXPECT_NEAR(plant.violation().rate, 60.0, 1e-12);  // 100 commanded, 40 allowed
  EXPECT_GT(plant.violation().thrust, 0.0);          // gamma_0 would pass 7.5 N
  EXPECT_GT(plant.violation().rate_steps, 0);
  EXPECT_DOUBLE_EQ(plant.state()(13), 7.5);          // saturated at the true bound
  EXPECT_NEAR(plant.state()(16), 7.4 - 0.3, 1e-12);  // within the bounds: integrated exactly
  u << 0.0, 0.0, 0.0, std::numeric_limits<double>::quiet_NaN();
  plant.advance(u, 0.002);
  EXPECT_TRUE(plant.state().allFinite());
  EXPECT_EQ(plant.violation().rate, std::numeric_limits<double>::infinity());
}

TEST(Plant, WindGustPushesTheVehicle) {
  const GtmrParameters p = presets::quadrotorX();
  WindConfig w;
  w.gusts.push_back({0.0, 1.0, Eigen::Vector3d(2.0, 0.0, 0.0)});
  EXPECT_NEAR(w.force(0.5).x(), 2.0, 1e-12);
  EXPECT_NEAR(w.force(1.5).x(), 0.0, 1e-12);
  Plant plant(p, std::vector<double>(4, 1.0), 1e-3, w);
  Eigen::VectorXd x(17);
  x << 0.0, 0.0, 1.0, quatIdentity(), Eigen::VectorXd::Zero(6),
      hoverThrusts(p, std::vector<double>(4, 1.0), quatIdentity());
  plant.reset(x);
  plant.advance(Eigen::VectorXd::Zero(4), 1.0);
  // Impulse of the 1 - cos gust: 1 N s over 1.3 kg.
  EXPECT_NEAR(plant.state()(7), 1.0 / 1.3, 1e-6);
}

}  // namespace
}  // namespace pnmpc::sim
