// Corner projection (14)-(16) and the two covariance formulas (13) / full marginal.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "perception/fd.hpp"
#include "pnmpc/perception/marker_covariance.hpp"

namespace {

using pnmpc::MarkerCornerJacobian;
using pnmpc::MarkerCorners;
using pnmpc::MarkerCovarianceModel;
using pnmpc::MarkerCovarianceStatus;
using Vec6 = Eigen::Matrix<double, 6, 1>;

pnmpc::CameraIntrinsics intrinsics() { return {600.0, 610.0, 320.0, 240.0, 640, 480, {}}; }

TEST(MarkerCornerProjection, JacobianMatchesCentralDifferences) {
  const pnmpc::CameraIntrinsics K = intrinsics();
  const double l = 0.2;
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.6, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0.15, -0.1, 1.8);
  MarkerCorners c;
  MarkerCornerJacobian J;
  ASSERT_EQ(pnmpc::markerCornerProjection(K, l, R, t, c, &J), MarkerCovarianceStatus::Ok);
  const auto f = [&](const Vec6& d) {
    MarkerCorners out;
    pnmpc::markerCornerProjection(K, l, R * pnmpc::detail::expSO3(d.tail<3>()), t + d.head<3>(),
                                  out);
    return out;
  };
  const MarkerCornerJacobian Jfd = pnmpc::test::centralDifference<8, 6>(f, Vec6::Zero());
  EXPECT_LT(pnmpc::test::relativeError(J, Jfd), 1e-6);
  // Corner 0 is the top-left one (x left, y up in the marker frame -> up-left in the image
  // for a marker facing the camera).
  MarkerCorners c0;
  pnmpc::markerCornerProjection(K, l,
                                Eigen::Matrix3d(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())),
                                Eigen::Vector3d(0, 0, 1), c0);
  EXPECT_LT(c0(0), K.cx);
  EXPECT_LT(c0(1), K.cy);
}

TEST(MarkerCovariance, PaperFormulaIsTheTranslationOnlyInverse) {
  const pnmpc::CameraIntrinsics K = intrinsics();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d t(0.1, 0.05, 1.5);
  const double sigma = 0.7;
  MarkerCorners c;
  MarkerCornerJacobian J;
  ASSERT_EQ(pnmpc::markerCornerProjection(K, 0.15, R, t, c, &J), MarkerCovarianceStatus::Ok);
  const Eigen::Matrix<double, 8, 3> JM = J.leftCols<3>();
  const Eigen::Matrix3d paper_ref = sigma * sigma * (JM.transpose() * JM).inverse();
  const Eigen::Matrix<double, 6, 6> N = J.transpose() * J;
  const Eigen::Matrix<double, 6, 6> full = sigma * sigma * N.inverse();
  Eigen::Matrix3d paper, marginal;
  ASSERT_EQ(pnmpc::markerCovariance(K, 0.15, R, t, sigma, MarkerCovarianceModel::Paper, paper),
            MarkerCovarianceStatus::Ok);
  ASSERT_EQ(
      pnmpc::markerCovariance(K, 0.15, R, t, sigma, MarkerCovarianceModel::FullMarginal, marginal),
      MarkerCovarianceStatus::Ok);
  EXPECT_LT(pnmpc::test::relativeError(paper, paper_ref), 1e-9);
  EXPECT_LT(pnmpc::test::relativeError(marginal, full.topLeftCorner<3, 3>().eval()), 1e-9);
  // Conditioning on a known rotation can only shrink the covariance: marginal - paper is PSD.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(marginal - paper);
  EXPECT_GT(eig.eigenvalues().minCoeff(), -1e-12 * marginal.norm());
  EXPECT_GT(marginal.trace(), paper.trace());
}

TEST(MarkerCovariance, BadOrDegenerateInputsGiveAStatusAndNoNaN) {
  const pnmpc::CameraIntrinsics K = intrinsics();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  Eigen::Matrix3d S = Eigen::Matrix3d::Constant(42.0);
  const auto m = MarkerCovarianceModel::FullMarginal;
  EXPECT_EQ(pnmpc::markerCovariance(K, 0.15, R, Eigen::Vector3d(0, 0, -2), 1.0, m, S),
            MarkerCovarianceStatus::BehindCamera);
  EXPECT_EQ(pnmpc::markerCovariance(K, 0.0, R, Eigen::Vector3d(0, 0, 2), 1.0, m, S),
            MarkerCovarianceStatus::InvalidInput);
  EXPECT_EQ(pnmpc::markerCovariance(K, 0.15, R, Eigen::Vector3d(0, std::nan(""), 2), 1.0, m, S),
            MarkerCovarianceStatus::InvalidInput);
  EXPECT_EQ(pnmpc::markerCovariance(K, 0.15, R, Eigen::Vector3d(0, 0, 2), -1.0, m, S),
            MarkerCovarianceStatus::InvalidInput);
  // A marker 1e-320 m wide (a denormal): its corners coincide in double precision and the
  // rotation columns of J vanish, so the pose is unobservable.
  EXPECT_EQ(pnmpc::markerCovariance(K, 1e-320, R, Eigen::Vector3d(0, 0, 2), 1.0, m, S),
            MarkerCovarianceStatus::Degenerate);
  // Edge-on and far away are poorly conditioned in metres but not rank deficient: finite.
  Eigen::Matrix3d S_far;
  EXPECT_EQ(pnmpc::markerCovariance(K, 0.15, R, Eigen::Vector3d(0, 0, 1e4), 1.0, m, S_far),
            MarkerCovarianceStatus::Ok);
  EXPECT_TRUE(S_far.allFinite());
  EXPECT_EQ(S, Eigen::Matrix3d::Constant(42.0));

  MarkerCorners good;
  pnmpc::markerCornerProjection(K, 0.15, R, Eigen::Vector3d(0, 0, 2), good);
  EXPECT_EQ(pnmpc::checkMarkerCorners(good), MarkerCovarianceStatus::Ok);
  MarkerCorners collinear;
  collinear << 100, 100, 200, 100, 300, 100, 400, 100;
  EXPECT_EQ(pnmpc::checkMarkerCorners(collinear), MarkerCovarianceStatus::Degenerate);
  MarkerCorners coincident = good;
  coincident.segment<2>(2) = coincident.segment<2>(0);
  EXPECT_EQ(pnmpc::checkMarkerCorners(coincident), MarkerCovarianceStatus::Degenerate);
  MarkerCorners crossed = good;  // swap two corners: a bow-tie
  crossed.segment<2>(2).swap(crossed.segment<2>(4));
  EXPECT_EQ(pnmpc::checkMarkerCorners(crossed), MarkerCovarianceStatus::Degenerate);
  MarkerCorners nan_corner = good;
  nan_corner(3) = std::nan("");
  EXPECT_EQ(pnmpc::checkMarkerCorners(nan_corner), MarkerCovarianceStatus::InvalidInput);
}

}  // namespace
