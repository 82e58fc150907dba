#include <gtest/gtest.h>

#include "model/model_fixtures.hpp"
#include "pnmpc/core/integrator.hpp"
#include "support/alloc_counter.hpp"

namespace pnmpc {
namespace {

using test::randomInput;
using test::randomState;
using test::relativeError;

template <int N>
void checkSensitivities(const GtmrParameters& p, int substeps, unsigned seed) {
  using M = Gtmr<N>;
  const M model(p);
  const Rk4<M> rk4(model, 0.05, substeps);
  std::mt19937 rng(seed);
  for (int trial = 0; trial < 40; ++trial) {
    const typename M::State x = randomState<N>(rng);
    const typename M::Input u = randomInput<N>(rng);
    typename M::State xn;
    typename Rk4<M>::MatrixA A, A_fd;
    typename Rk4<M>::MatrixB B, B_fd;
    rk4.integrate(x, u, xn, A, B);
    typename M::State xn_plain;
    rk4.integrate(x, u, xn_plain);
    EXPECT_LT((xn - xn_plain).norm(), 1e-14);
    const double h = 1e-6;
    for (int j = 0; j < M::kNdx; ++j) {
      typename M::Tangent d = M::Tangent::Zero();
      d(j) = h;
      typename M::State xp, xm, yp, ym;
      M::retract(x, d, xp);
      M::retract(x, -d, xm);
      rk4.integrate(xp, u, yp);
      rk4.integrate(xm, u, ym);
      typename M::Tangent dp, dm;
      M::difference(yp, xn, dp);
      M::difference(ym, xn, dm);
      A_fd.col(j) = (dp - dm) / (2 * h);
    }
    for (int j = 0; j < M::kNu; ++j) {
      typename M::Input up = u, um = u;
      up(j) += h;
      um(j) -= h;
      typename M::State yp, ym;
      rk4.integrate(x, up, yp);
      rk4.integrate(x, um, ym);
      typename M::Tangent dp, dm;
      M::difference(yp, xn, dp);
      M::difference(ym, xn, dm);
      B_fd.col(j) = (dp - dm) / (2 * h);
    }
    EXPECT_LT(relativeError(A, A_fd), 1e-6) << "trial " << trial;
    EXPECT_LT(relativeError(B, B_fd), 1e-6) << "trial " << trial;
    // The thrust rows the condensing relies on (Gtmr::kIntegratedInputs): exactly [0 I dt I].
    for (int i = M::kNdx - M::kIntegratedInputs; i < M::kNdx; ++i) {
      const int j = i - M::kNdx + M::kNu;
      for (int c = 0; c < M::kNdx; ++c) EXPECT_EQ(A(i, c), c == i ? 1.0 : 0.0) << i << " " << c;
      for (int c = 0; c < M::kNu; ++c) {
        if (c == j)
          EXPECT_NEAR(B(i, c), 0.05, 1e-15);
        else
          EXPECT_EQ(B(i, c), 0.0) << i << " " << c;
      }
    }
  }
}

TEST(Rk4, SensitivitiesMatchCentralDifferencesQuad) {
  checkSensitivities<4>(presets::quadrotorX(), 1, 11);
  checkSensitivities<4>(presets::quadrotorX(), 3, 12);
  checkSensitivities<4>(test::withFullInertia(presets::quadrotorX()), 1, 15);
}

TEST(Rk4, SensitivitiesMatchCentralDifferencesHexa) {
  checkSensitivities<6>(presets::tiltedHexarotor(), 1, 13);
  checkSensitivities<6>(presets::tiltedHexarotor(), 2, 14);
  checkSensitivities<6>(test::withFullInertia(presets::tiltedHexarotor()), 1, 16);
}

// A tumbling flight: asymmetric inertia, uneven thrusts and thrust rates, large body rates.
GtmrParameters tumblingQuad() {
  GtmrParameters p = presets::quadrotorX();
  p.inertia << 0.015, 0.001, -0.002, 0.001, 0.021, 0.0005, -0.002, 0.0005, 0.03;
  return p;
}

Gtmr<4>::State tumblingStart() {
  Gtmr<4>::State x;
  x << 0, 0, 1, quatExp(Eigen::Vector3d(0.4, -0.3, 1.0)), 1.0, -0.5, 0.2, 4.0, -3.0, 6.0, 2.0, 4.5,
      3.0, 5.0;
  return x;
}

Gtmr<4>::State integrateFor(const Rk4<Gtmr<4>>& rk4, Gtmr<4>::State x, const Gtmr<4>::Input& u,
                            int steps) {
  Gtmr<4>::State y;
  for (int k = 0; k < steps; ++k) {
    rk4.integrate(x, u, y);
    x = y;
  }
  return x;
}

TEST(Rk4, IsFourthOrderOnATumblingTrajectory) {
  const Gtmr<4> quad(tumblingQuad());
  const Gtmr<4>::Input u(8.0, -6.0, 3.0, -2.0);
  const double T = 0.4;
  const Gtmr<4>::State ref = integrateFor(Rk4<Gtmr<4>>(quad, T / 4096), tumblingStart(), u, 4096);
  double previous = 0.0;
  for (int steps : {8, 16, 32, 64}) {
    const Gtmr<4>::State x = integrateFor(Rk4<Gtmr<4>>(quad, T / steps), tumblingStart(), u, steps);
    Gtmr<4>::Tangent e;
    Gtmr<4>::difference(x, ref, e);
    const double err = e.norm();
    if (previous > 0.0) {
      const double ratio = previous / err;
      EXPECT_GT(ratio, 14.0) << steps << " steps";
      EXPECT_LT(ratio, 18.5) << steps << " steps";
    }
    previous = err;
  }
}

TEST(Rk4, FreeFallMatchesClosedForm) {
  const Gtmr<4> quad(presets::quadrotorX());
  const Rk4<Gtmr<4>> rk4(quad, 0.1, 2);
  Gtmr<4>::State x =
      Gtmr<4>::makeState(Eigen::Vector3d(1, 2, 50), quatIdentity(), Gtmr<4>::Thrusts::Zero());
  const Eigen::Vector3d v0(1.0, -2.0, 3.0);
  x.segment<3>(Gtmr<4>::kV) = v0;
  const Gtmr<4>::State xT = integrateFor(rk4, x, Gtmr<4>::Input::Zero(), 20);
  const double t = 2.0;
  const Eigen::Vector3d p_exact =
      Eigen::Vector3d(1, 2, 50) + v0 * t - 0.5 * 9.81 * t * t * Eigen::Vector3d::UnitZ();
  EXPECT_LT((xT.segment<3>(Gtmr<4>::kP) - p_exact).norm(), 1e-11);
  EXPECT_LT((xT.segment<3>(Gtmr<4>::kV) - (v0 - 9.81 * t * Eigen::Vector3d::UnitZ())).norm(),
            1e-11);
}

// Torque-free axisymmetric body, J = diag(I1, I1, I3): omega_z is constant and (omega_x,
// omega_y) rotate at lambda = (I3 - I1) / I1 omega_z; the world angular momentum R J omega is
// constant.
TEST(Rk4, TorqueFreeRotationMatchesClosedForm) {
  GtmrParameters p = presets::quadrotorX();
  p.gravity = 0.0;
  const double I1 = 0.015, I3 = 0.025;
  p.inertia = Eigen::Vector3d(I1, I1, I3).asDiagonal();
  const Gtmr<4> quad(p);
  const Rk4<Gtmr<4>> rk4(quad, 0.005);
  Gtmr<4>::State x = Gtmr<4>::makeState(
      Eigen::Vector3d::Zero(), quatExp(Eigen::Vector3d(0.2, 0.1, -0.3)), Gtmr<4>::Thrusts::Zero());
  const Eigen::Vector3d w0(2.0, -1.0, 5.0);
  x.segment<3>(Gtmr<4>::kW) = w0;
  const Eigen::Vector3d L0 = quatToRotation(x.segment<4>(Gtmr<4>::kQ)) * (p.inertia * w0);
  const int steps = 400;
  const Gtmr<4>::State xT = integrateFor(rk4, x, Gtmr<4>::Input::Zero(), steps);
  const double t = steps * 0.005, lambda = (I3 - I1) / I1 * w0.z();
  const Eigen::Vector3d w_exact(w0.x() * std::cos(lambda * t) - w0.y() * std::sin(lambda * t),
                                w0.x() * std::sin(lambda * t) + w0.y() * std::cos(lambda * t),
                                w0.z());
  EXPECT_LT((xT.segment<3>(Gtmr<4>::kW) - w_exact).norm(), 1e-7);
  const Eigen::Vector3d LT =
      quatToRotation(xT.segment<4>(Gtmr<4>::kQ)) * (p.inertia * xT.segment<3>(Gtmr<4>::kW));
  EXPECT_LT((LT - L0).norm(), 1e-7 * L0.norm());
}

TEST(Rk4, QuaternionStaysUnit) {
  const Gtmr<4> quad(tumblingQuad());
  const Rk4<Gtmr<4>> rk4(quad, 0.01);
  Gtmr<4>::State x = tumblingStart(), y;
  double worst = 0.0;
  for (int k = 0; k < 10000; ++k) {
    rk4.integrate(x, Gtmr<4>::Input::Zero(), y);
    worst = std::max(worst, std::abs(y.segment<4>(Gtmr<4>::kQ).norm() - 1.0));
    x = y;
  }
  EXPECT_LT(worst, 1e-14);
}

// The integrator is generic: a damped pendulum (not an aircraft) with its exact linearisation.
struct Pendulum {
  static constexpr int kNx = 2, kNdx = 2, kNu = 1;
  using State = Eigen::Vector2d;
  using Input = Eigen::Matrix<double, 1, 1>;
  using Sensitivity = Eigen::Matrix<double, 2, 3>;
  void dynamics(const State& x, const Input& u, State& xd) const noexcept {
    xd << x(1), -9.81 * std::sin(x(0)) - 0.1 * x(1) + u(0);
  }
  void sensitivityRate(const State& x, const Input& u, const Sensitivity& S, State& xd,
                       Sensitivity& K) const noexcept {
    dynamics(x, u, xd);
    Eigen::Matrix2d F;
    F << 0, 1, -9.81 * std::cos(x(0)), -0.1;
    K = F * S;
    K(1, 2) += 1.0;
  }
  void tangentToEmbedding(const State&, Eigen::Matrix2d& E) const noexcept { E.setIdentity(); }
  void projectToTangent(const State&, const Sensitivity& S,
                        Eigen::Matrix<double, 2, 3>& AB) const noexcept {
    AB = S;
  }
  void normalize(State&) const noexcept {}
};

TEST(Rk4, TakesAnyModelWithTheInterface) {
  const Pendulum pend;
  const Rk4<Pendulum> rk4(pend, 0.05, 2);
  const Pendulum::State x(0.7, -0.3);
  const Pendulum::Input u = Pendulum::Input::Constant(0.5);
  Pendulum::State xn, xp, xm;
  Eigen::Matrix2d A, A_fd;
  Eigen::Vector2d B, B_fd;
  rk4.integrate(x, u, xn, A, B);
  for (int j = 0; j < 2; ++j) {
    Pendulum::State d = Pendulum::State::Zero();
    d(j) = 1e-6;
    rk4.integrate(x + d, u, xp);
    rk4.integrate(x - d, u, xm);
    A_fd.col(j) = (xp - xm) / 2e-6;
  }
  rk4.integrate(x, u + Pendulum::Input::Constant(1e-6), xp);
  rk4.integrate(x, u - Pendulum::Input::Constant(1e-6), xm);
  B_fd = (xp - xm) / 2e-6;
  EXPECT_LT(relativeError(A, A_fd), 1e-8);
  EXPECT_LT(relativeError(B, B_fd), 1e-8);
}

TEST(Rk4, IntegrationWithSensitivitiesAllocatesNothing) {
  if (!test::allocationCountingAvailable()) GTEST_SKIP() << "allocation counting unavailable";
  const Gtmr<6> hexa(presets::tiltedHexarotor());
  const Rk4<Gtmr<6>> rk4(hexa, 0.05, 4);
  std::mt19937 rng(7);
  const Gtmr<6>::State x = randomState<6>(rng);
  const Gtmr<6>::Input u = randomInput<6>(rng);
  Gtmr<6>::State xn;
  Rk4<Gtmr<6>>::MatrixA A;
  Rk4<Gtmr<6>>::MatrixB B;
  Eigen::Vector3d a, wd;
  Gtmr<6>::RowJacobian Ja, Jw;
  Gtmr<6>::Tangent d;
  test::AllocationCounter counter;
  rk4.integrate(x, u, xn, A, B);
  rk4.integrate(x, u, xn);
  hexa.accelerations(x, a, wd, Ja, Jw);
  Gtmr<6>::difference(xn, x, d);
  Gtmr<6>::retract(x, d, xn);
  EXPECT_EQ(counter.count(), 0);
}

}  // namespace
}  // namespace pnmpc
