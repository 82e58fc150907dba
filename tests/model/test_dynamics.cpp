#include <gtest/gtest.h>

#include "model/model_fixtures.hpp"

namespace pnmpc {
namespace {

using test::randomInput;
using test::randomState;
using test::relativeError;

template <int N>
void checkAccelerationJacobians(const GtmrParameters& p, unsigned seed) {
  using M = Gtmr<N>;
  const M model(p);
  std::mt19937 rng(seed);
  for (int trial = 0; trial < 50; ++trial) {
    const typename M::State x = randomState<N>(rng);
    Eigen::Vector3d a, wd;
    typename M::RowJacobian Ja, Jw, Ja_fd, Jw_fd;
    model.accelerations(x, a, wd, Ja, Jw);
    const double h = 1e-6;
    for (int j = 0; j < M::kNdx; ++j) {
      typename M::Tangent d = M::Tangent::Zero();
      typename M::State xp, xm;
      d(j) = h;
      M::retract(x, d, xp);
      M::retract(x, -d, xm);
      Eigen::Vector3d ap, wp, am, wm;
      model.accelerations(xp, ap, wp);
      model.accelerations(xm, am, wm);
      Ja_fd.col(j) = (ap - am) / (2 * h);
      Jw_fd.col(j) = (wp - wm) / (2 * h);
    }
    EXPECT_LT(relativeError(Ja, Ja_fd), 1e-6);
    EXPECT_LT(relativeError(Jw, Jw_fd), 1e-6);
  }
}

TEST(Dynamics, AccelerationJacobiansMatchCentralDifferences) {
  checkAccelerationJacobians<4>(presets::quadrotorX(), 1);
  checkAccelerationJacobians<6>(presets::tiltedHexarotor(), 2);
  checkAccelerationJacobians<4>(test::withFullInertia(presets::quadrotorX()), 5);
  checkAccelerationJacobians<6>(test::withFullInertia(presets::tiltedHexarotor()), 6);
}

template <int N>
void checkEmbeddingJacobian(const GtmrParameters& p, unsigned seed) {
  using M = Gtmr<N>;
  const M model(p);
  std::mt19937 rng(seed);
  for (int trial = 0; trial < 50; ++trial) {
    const typename M::State x = randomState<N>(rng);
    const typename M::Input u = randomInput<N>(rng);
    Eigen::Matrix<double, M::kNx, M::kNx> Fx, Fx_fd;
    Eigen::Matrix<double, M::kNx, M::kNu> Fu, Fu_fd;
    model.dynamicsJacobians(x, u, Fx, Fu);
    const double h = 1e-6;
    for (int j = 0; j < M::kNx; ++j) {
      typename M::State xp = x, xm = x, fp, fm;
      xp(j) += h;
      xm(j) -= h;
      model.dynamics(xp, u, fp);
      model.dynamics(xm, u, fm);
      Fx_fd.col(j) = (fp - fm) / (2 * h);
    }
    for (int j = 0; j < M::kNu; ++j) {
      typename M::Input up = u, um = u;
      typename M::State fp, fm;
      up(j) += h;
      um(j) -= h;
      model.dynamics(x, up, fp);
      model.dynamics(x, um, fm);
      Fu_fd.col(j) = (fp - fm) / (2 * h);
    }
    EXPECT_LT(relativeError(Fx, Fx_fd), 1e-6);
    EXPECT_LT(relativeError(Fu, Fu_fd), 1e-6);
  }
}

TEST(Dynamics, EmbeddingJacobiansMatchCentralDifferences) {
  checkEmbeddingJacobian<4>(presets::quadrotorX(), 3);
  checkEmbeddingJacobian<6>(presets::tiltedHexarotor(), 4);
  checkEmbeddingJacobian<4>(test::withFullInertia(presets::quadrotorX()), 7);
  checkEmbeddingJacobian<6>(test::withFullInertia(presets::tiltedHexarotor()), 8);
}

// The body-frame kinematics q_dot = 1/2 q ⊗ [0; omega]: over a short time the integrated
// rotation equals q ⊗ Exp(omega t) for a constant body rate (no torque about a principal axis
// of a symmetric body: omega stays constant).
TEST(Dynamics, QuaternionKinematicsAreBodyFrame) {
  GtmrParameters p = presets::quadrotorX();
  p.gravity = 0.0;
  const Gtmr<4> quad(p);
  const Quat q0 = quatExp(Eigen::Vector3d(0.3, -0.2, 0.5));
  Gtmr<4>::State x = Gtmr<4>::makeState(Eigen::Vector3d::Zero(), q0, Gtmr<4>::Thrusts::Zero());
  x.segment<3>(Gtmr<4>::kW) = Eigen::Vector3d(0.0, 0.0, 1.5);  // about z_B, a principal axis
  Gtmr<4>::State xdot;
  quad.dynamics(x, Gtmr<4>::Input::Zero(), xdot);
  const double t = 1e-6;
  const Quat q_fd = (quatMultiply(q0, quatExp(Eigen::Vector3d(0, 0, 1.5 * t))) -
                     quatMultiply(q0, quatExp(Eigen::Vector3d(0, 0, -1.5 * t)))) /
                    (2 * t);
  EXPECT_LT((xdot.segment<4>(Gtmr<4>::kQ) - q_fd).norm(), 1e-8);
}

TEST(Manifold, RetractAndDifferenceAreInverse) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 0.5);
  for (int trial = 0; trial < 100; ++trial) {
    const Gtmr<4>::State x = test::randomState<4>(rng);
    Gtmr<4>::Tangent d, back;
    for (int i = 0; i < d.size(); ++i) d(i) = n(rng);
    Gtmr<4>::State y;
    Gtmr<4>::retract(x, d, y);
    EXPECT_NEAR(y.segment<4>(Gtmr<4>::kQ).norm(), 1.0, 1e-14);
    Gtmr<4>::difference(y, x, back);
    EXPECT_LT((back - d).norm(), 1e-12);
  }
}

}  // namespace
}  // namespace pnmpc
