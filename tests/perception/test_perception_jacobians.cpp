// Every perception Jacobian against central differences (relative error < 1e-6).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "perception/fd.hpp"
#include "pnmpc/perception/camera.hpp"
#include "pnmpc/perception/feature_kinematics.hpp"
#include "pnmpc/perception/perception_terms.hpp"
#include "support/alloc_counter.hpp"

namespace {

using Vec12 = Eigen::Matrix<double, 12, 1>;
using pnmpc::FeatureStateJacobian;
using pnmpc::test::centralDifference;
using pnmpc::test::relativeError;

struct Scene {
  pnmpc::CameraExtrinsics ext;
  Eigen::Vector3d p{0.4, -1.1, 1.6};
  Eigen::Matrix3d R;
  Eigen::Vector3d v{0.7, -0.3, 0.2};
  Eigen::Vector3d w{0.4, -0.8, 1.3};
  Eigen::Vector3d p_M{2.5, 0.3, 0.2};
  Eigen::Vector3d v_M{0.2, 0.5, -0.1};

  Scene() {
    // A tilted, forward-looking camera 10 cm ahead of the centre of mass.
    ext.R_BC = (Eigen::AngleAxisd(-1.4, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(1.5707963, Eigen::Vector3d::UnitZ()))
                   .toRotationMatrix();
    ext.p_BC << 0.1, 0.02, -0.05;
    R = Eigen::Quaterniond(0.95, 0.1, -0.2, 0.3).normalized().toRotationMatrix();
  }

  // The state moved along the tangent [dp dtheta dv domega], q <- q ⊗ Exp(dtheta).
  void perturbed(const Vec12& dx, Eigen::Vector3d& pp, Eigen::Matrix3d& RR, Eigen::Vector3d& vv,
                 Eigen::Vector3d& ww) const {
    pp = p + dx.segment<3>(0);
    RR = R * pnmpc::detail::expSO3(dx.segment<3>(3));
    vv = v + dx.segment<3>(6);
    ww = w + dx.segment<3>(9);
  }
};

TEST(PerceptionJacobians, FeatureInCameraMatchesTheDefinitionAndCentralDifferences) {
  const Scene sc;
  FeatureStateJacobian J;
  Eigen::Matrix3d J_pM;
  const Eigen::Vector3d s = pnmpc::featureInCamera(sc.ext, sc.p, sc.R, sc.p_M, &J, &J_pM);
  const Eigen::Vector3d expected =
      sc.ext.R_BC.transpose() * (sc.R.transpose() * (sc.p_M - sc.p) - sc.ext.p_BC);
  EXPECT_LT((s - expected).norm(), 1e-14);
  const auto f = [&](const Vec12& dx) {
    Eigen::Vector3d pp, vv, ww;
    Eigen::Matrix3d RR;
    sc.perturbed(dx, pp, RR, vv, ww);
    return pnmpc::featureInCamera(sc.ext, pp, RR, sc.p_M);
  };
  EXPECT_LT(relativeError(J, centralDifference<3, 12>(f, Vec12::Zero())), 1e-6);
  const auto g = [&](const Eigen::Vector3d& pm) {
    return pnmpc::featureInCamera(sc.ext, sc.p, sc.R, pm);
  };
  EXPECT_LT(relativeError(J_pM, centralDifference<3, 3>(g, sc.p_M)), 1e-6);
}

TEST(PerceptionJacobians, FeatureVelocityMatchesTimeDerivativeAndCentralDifferences) {
  const Scene sc;
  Eigen::Vector3d s, sd;
  FeatureStateJacobian J_s, J_sd;
  pnmpc::featureKinematics(sc.ext, sc.p, sc.R, sc.v, sc.w, sc.p_M, sc.v_M, s, sd, &J_s, &J_sd);
  // s_dot is the time derivative of s along the motion (p + v t, R Exp(w t), p_M + v_M t).
  const double h = 1e-6;
  const auto sAt = [&](double t) {
    return pnmpc::featureInCamera(sc.ext, sc.p + sc.v * t, sc.R * pnmpc::detail::expSO3(sc.w * t),
                                  sc.p_M + sc.v_M * t);
  };
  EXPECT_LT(relativeError(sd, ((sAt(h) - sAt(-h)) / (2 * h)).eval()), 1e-6);
  // Static feature: s_dot = -v_c - omega_c x s (DESIGN.md).
  Eigen::Vector3d s0, sd0, vc, wc;
  pnmpc::featureKinematics(sc.ext, sc.p, sc.R, sc.v, sc.w, sc.p_M, Eigen::Vector3d::Zero(), s0,
                           sd0);
  pnmpc::cameraTwist(sc.ext, sc.R, sc.v, sc.w, vc, wc);
  EXPECT_LT((sd0 - (-vc - wc.cross(s0))).norm(), 1e-12);

  const auto fs = [&](const Vec12& dx) {
    Eigen::Vector3d pp, vv, ww, a, b;
    Eigen::Matrix3d RR;
    sc.perturbed(dx, pp, RR, vv, ww);
    pnmpc::featureKinematics(sc.ext, pp, RR, vv, ww, sc.p_M, sc.v_M, a, b);
    return a;
  };
  const auto fsd = [&](const Vec12& dx) {
    Eigen::Vector3d pp, vv, ww, a, b;
    Eigen::Matrix3d RR;
    sc.perturbed(dx, pp, RR, vv, ww);
    pnmpc::featureKinematics(sc.ext, pp, RR, vv, ww, sc.p_M, sc.v_M, a, b);
    return b;
  };
  EXPECT_LT(relativeError(J_s, centralDifference<3, 12>(fs, Vec12::Zero())), 1e-6);
  EXPECT_LT(relativeError(J_sd, centralDifference<3, 12>(fsd, Vec12::Zero())), 1e-6);
}

TEST(PerceptionJacobians, QuaternionOverloadAgreesWithTheRotationMatrixOne) {
  const Scene sc;
  const Eigen::Quaterniond q(0.95, 0.1, -0.2, 0.3);  // [w x y z], normalised inside
  Eigen::Vector3d s1, sd1, s2, sd2;
  FeatureStateJacobian J1, Jd1, J2, Jd2;
  pnmpc::featureKinematics(sc.ext, sc.p, q, sc.v, sc.w, sc.p_M, sc.v_M, s1, sd1, &J1, &Jd1);
  pnmpc::featureKinematics(sc.ext, sc.p, sc.R, sc.v, sc.w, sc.p_M, sc.v_M, s2, sd2, &J2, &Jd2);
  EXPECT_LT((s1 - s2).norm(), 1e-14);
  EXPECT_LT((sd1 - sd2).norm(), 1e-14);
  EXPECT_LT((J1 - J2).norm() + (Jd1 - Jd2).norm(), 1e-13);
  const Eigen::Vector4d wxyz(0.95, 0.1, -0.2, 0.3);
  EXPECT_LT((pnmpc::rotationFromWxyz(wxyz) - sc.R).norm(), 1e-14);
}

TEST(PerceptionJacobians, MarkerPoseInCameraMapsMarkerPointsLikeTheVehicleGeometry) {
  const Scene sc;
  const Eigen::Matrix3d R_WM =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1.0, -0.5, 0.2).normalized()).toRotationMatrix();
  Eigen::Matrix3d R_CM;
  Eigen::Vector3d t_CM;
  pnmpc::markerPoseInCamera(sc.ext, sc.p, sc.R, sc.p_M, R_WM, R_CM, t_CM);
  const Eigen::Vector3d x_M(0.1, -0.05, 0.0);  // a point on the marker
  const Eigen::Vector3d direct = pnmpc::featureInCamera(sc.ext, sc.p, sc.R, sc.p_M + R_WM * x_M);
  EXPECT_LT((R_CM * x_M + t_CM - direct).norm(), 1e-14);
}

TEST(PerceptionJacobians, CameraTwistMatchesCentralDifferences) {
  const Scene sc;
  Eigen::Vector3d vc, wc;
  FeatureStateJacobian J_v, J_w;
  pnmpc::cameraTwist(sc.ext, sc.R, sc.v, sc.w, vc, wc, &J_v, &J_w);
  const auto f = [&](const Vec12& dx, bool lin) {
    Eigen::Vector3d pp, vv, ww, a, b;
    Eigen::Matrix3d RR;
    sc.perturbed(dx, pp, RR, vv, ww);
    pnmpc::cameraTwist(sc.ext, RR, vv, ww, a, b);
    return lin ? a : b;
  };
  const auto fv = [&](const Vec12& dx) { return f(dx, true); };
  const auto fw = [&](const Vec12& dx) { return f(dx, false); };
  EXPECT_LT(relativeError(J_v, centralDifference<3, 12>(fv, Vec12::Zero())), 1e-6);
  EXPECT_LT(relativeError(J_w, centralDifference<3, 12>(fw, Vec12::Zero())), 1e-6);
}

TEST(PerceptionJacobians, CosBetaAndItsRateMatchCentralDifferences) {
  const Eigen::Vector3d s(0.4, -0.7, 2.1), sd(0.3, 0.9, -0.5);
  double c = 0.0, cd = 0.0;
  Eigen::RowVector3d J_c, J_cd_s, J_cd_sd;
  ASSERT_EQ(pnmpc::cosBeta(s, c, &J_c), pnmpc::PerceptionStatus::Ok);
  ASSERT_EQ(pnmpc::cosBetaRate(s, sd, cd, &J_cd_s, &J_cd_sd), pnmpc::PerceptionStatus::Ok);
  EXPECT_NEAR(c, s.z() / s.norm(), 1e-15);
  // c_dot is the time derivative of c along s + sd t.
  const double h = 1e-6;
  double cp = 0.0, cm = 0.0;
  pnmpc::cosBeta(s + h * sd, cp);
  pnmpc::cosBeta(s - h * sd, cm);
  EXPECT_NEAR(cd, (cp - cm) / (2 * h), 1e-8);

  using V1 = Eigen::Matrix<double, 1, 1>;
  const auto fc = [&](const Eigen::Vector3d& x) {
    V1 out;
    pnmpc::cosBeta(x, out(0));
    return out;
  };
  const auto fcd_s = [&](const Eigen::Vector3d& x) {
    V1 out;
    pnmpc::cosBetaRate(x, sd, out(0));
    return out;
  };
  const auto fcd_sd = [&](const Eigen::Vector3d& x) {
    V1 out;
    pnmpc::cosBetaRate(s, x, out(0));
    return out;
  };
  EXPECT_LT(relativeError(J_c, centralDifference<1, 3>(fc, s)), 1e-6);
  EXPECT_LT(relativeError(J_cd_s, centralDifference<1, 3>(fcd_s, s)), 1e-6);
  EXPECT_LT(relativeError(J_cd_sd, centralDifference<1, 3>(fcd_sd, sd)), 1e-6);
}

TEST(PerceptionJacobians, ChainedCosBetaThroughTheStateMatchesCentralDifferences) {
  // The controller's chain: c_beta(s(x)), c_beta_dot(s(x), s_dot(x)).
  const Scene sc;
  Eigen::Vector3d s, sd;
  FeatureStateJacobian J_s, J_sd;
  pnmpc::featureKinematics(sc.ext, sc.p, sc.R, sc.v, sc.w, sc.p_M, sc.v_M, s, sd, &J_s, &J_sd);
  double c = 0.0, cd = 0.0;
  Eigen::RowVector3d J_c, J_cd_s, J_cd_sd;
  pnmpc::cosBeta(s, c, &J_c);
  pnmpc::cosBetaRate(s, sd, cd, &J_cd_s, &J_cd_sd);
  const Eigen::Matrix<double, 1, 12> J_cd_x = J_cd_s * J_s + J_cd_sd * J_sd;
  const auto f = [&](const Vec12& dx) {
    Eigen::Vector3d pp, vv, ww, a, b;
    Eigen::Matrix3d RR;
    sc.perturbed(dx, pp, RR, vv, ww);
    pnmpc::featureKinematics(sc.ext, pp, RR, vv, ww, sc.p_M, sc.v_M, a, b);
    Eigen::Matrix<double, 1, 1> out;
    pnmpc::cosBetaRate(a, b, out(0));
    return out;
  };
  EXPECT_LT(relativeError(J_cd_x, centralDifference<1, 12>(f, Vec12::Zero())), 1e-6);
}

TEST(PerceptionTerms, ControlLoopFunctionsAllocateNothing) {
  if (!pnmpc::test::allocationCountingAvailable()) GTEST_SKIP() << "allocation counting off";
  const Scene sc;
  pnmpc::CameraConfig cfg;
  cfg.intrinsics = {600.0, 600.0, 320.0, 240.0, 640, 480, {}};
  cfg.extrinsics = sc.ext;
  const pnmpc::Camera cam(cfg);
  Eigen::Vector3d s, sd, vc, wc;
  FeatureStateJacobian J_s, J_sd, J_v, J_w;
  pnmpc::FieldOfView::Rows rows;
  pnmpc::FieldOfView::RowsJacobian J_rows;
  Eigen::Vector2d px;
  pnmpc::Camera::Matrix23 J_px;
  double c = 0.0, cd = 0.0, acc = 0.0;
  Eigen::RowVector3d J_c, J_cd_s, J_cd_sd;
  pnmpc::test::AllocationCounter counter;
  for (int k = 0; k < 100; ++k) {
    pnmpc::featureKinematics(sc.ext, sc.p, sc.R, sc.v, sc.w, sc.p_M, sc.v_M, s, sd, &J_s, &J_sd);
    pnmpc::cameraTwist(sc.ext, sc.R, sc.v, sc.w, vc, wc, &J_v, &J_w);
    cam.fov().rows(s, rows, &J_rows);
    cam.project(s, px, &J_px);
    pnmpc::cosBeta(s, c, &J_c);
    pnmpc::cosBetaRate(s, sd, cd, &J_cd_s, &J_cd_sd);
    acc += c + cd + rows.sum() + px.sum();
  }
  EXPECT_EQ(counter.count(), 0);
  EXPECT_TRUE(std::isfinite(acc));
}

TEST(PerceptionTerms, DegenerateFeatureIsAStatusNotNaN) {
  double c = 5.0, cd = 5.0;
  Eigen::RowVector3d J;
  EXPECT_EQ(pnmpc::cosBeta(Eigen::Vector3d::Zero(), c, &J), pnmpc::PerceptionStatus::Degenerate);
  EXPECT_EQ(c, 0.0);
  EXPECT_TRUE(J.allFinite());
  EXPECT_EQ(pnmpc::cosBetaRate(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(std::nan(""), 0, 0), cd),
            pnmpc::PerceptionStatus::Degenerate);
  EXPECT_EQ(cd, 0.0);
}

}  // namespace
