#include <gtest/gtest.h>

#include <random>

#include "pnmpc/core/so3.hpp"

namespace pnmpc {
namespace {

TEST(So3, ExpLogRoundTrip) {
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int t = 0; t < 200; ++t) {
    Eigen::Vector3d th(u(rng), u(rng), u(rng));
    th *= 3.1 * std::abs(u(rng)) / std::max(1e-12, th.norm());  // angles up to 3.1 rad
    EXPECT_LT((quatLog(quatExp(th)) - th).norm(), 1e-12);
    EXPECT_NEAR(quatExp(th).norm(), 1.0, 1e-15);
  }
}

TEST(So3, RotationMatchesQuaternionAction) {
  const Quat q = quatExp(Eigen::Vector3d(0.4, -1.1, 0.7));
  const Eigen::Vector3d v(0.3, -2.0, 1.5);
  Quat pv;
  pv << 0.0, v;
  const Quat rotated = quatMultiply(quatMultiply(q, pv), quatConjugate(q));
  EXPECT_LT((quatToRotation(q) * v - rotated.tail<3>()).norm(), 1e-14);
}

// dLog(q ⊗ Exp(d))/dd = Jr^-1(Log q), also close to pi where the closed form is 0/0 naively.
TEST(So3, RightJacobianInverseMatchesCentralDifferences) {
  std::mt19937 rng(32);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (double angle : {1e-9, 1e-3, 0.5, 2.0, 3.0, 3.14159, 3.1415926}) {
    Eigen::Vector3d axis(u(rng), u(rng), u(rng));
    axis.normalize();
    const Eigen::Vector3d th = angle * axis;
    const Quat q = quatExp(th);
    const Eigen::Matrix3d J = rightJacobianInverse(th);
    ASSERT_TRUE(J.allFinite()) << angle;
    Eigen::Matrix3d J_fd;
    const double h = 1e-7;
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d d = h * Eigen::Vector3d::Unit(j);
      J_fd.col(j) =
          (quatLog(quatMultiply(q, quatExp(d))) - quatLog(quatMultiply(q, quatExp(-d)))) / (2 * h);
    }
    if (angle < 3.14) {  // at pi the shortest Log jumps, FD across it is meaningless
      EXPECT_LT((J - J_fd).cwiseAbs().maxCoeff(), 1e-6) << angle;
    }
    EXPECT_LT((J * rightJacobian(th) - Eigen::Matrix3d::Identity()).norm(), 1e-9) << angle;
  }
}

}  // namespace
}  // namespace pnmpc
