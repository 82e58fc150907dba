// Marker pose from its four detected corners by cv::solvePnP(SOLVEPNP_IPPE_SQUARE), with the
// position covariance of (13) and the full marginal (see perception/marker_covariance.hpp).
#pragma once

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <vector>

#include "pnmpc/perception/camera.hpp"
#include "pnmpc/perception/marker_covariance.hpp"

namespace pnmpc {

enum class MarkerPoseStatus {
  Ok,
  DegenerateCorners,  ///< non-convex, collinear or coincident corners: no PnP attempted
  PnpFailed,          ///< solvePnP returned false or a non-finite / behind-camera pose
  CovarianceFailed    ///< pose found, but the covariance is undefined (status in the estimate)
};

/// One marker pose measurement in the camera frame.
struct MarkerPoseEstimate {
  MarkerCorners corners = MarkerCorners::Zero();             ///< pixels as detected (OpenCV order)
  MarkerCorners corners_ideal = MarkerCorners::Zero();       ///< undistorted (ideal pinhole) pixels
  Eigen::Matrix3d R_CM = Eigen::Matrix3d::Identity();        ///< marker axes in the camera frame
  Eigen::Vector3d t_CM = Eigen::Vector3d::Zero();            ///< marker centre in the camera frame
  Eigen::Matrix3d Sigma_paper = Eigen::Matrix3d::Zero();     ///< (13), translation-only J_M
  Eigen::Matrix3d Sigma_marginal = Eigen::Matrix3d::Zero();  ///< block of sigma^2 (J^T J)^-1
  MarkerCovarianceStatus covariance_status = MarkerCovarianceStatus::InvalidInput;
  double reprojection_rms = 0.0;  ///< pixels, of the ideal corners at the PnP pose

  const Eigen::Matrix3d& covariance(MarkerCovarianceModel model) const noexcept {
    return model == MarkerCovarianceModel::Paper ? Sigma_paper : Sigma_marginal;
  }
};

/// How the pose is computed from the corners.
enum class MarkerPoseSolver {
  IppeSquare,        ///< cv::SOLVEPNP_IPPE_SQUARE alone (closed form from the homography)
  IppeSquareRefined  ///< then Levenberg-Marquardt on the reprojection error (the ML pose)
};

/// Pose of a square marker of side marker_size from its four pixel corners (OpenCV order),
/// with the covariances for isotropic corner noise pixel_sigma. With distortion, the corners
/// are undistorted first and everything else uses the ideal pinhole (14)-(16). The covariance
/// formulas are first-order for the maximum-likelihood pose; IPPE alone is not that estimator
/// and is noisier near a fronto-parallel view (docs/perception.md), hence the refinement.
inline MarkerPoseStatus estimateMarkerPose(
    const CameraIntrinsics& K, double marker_size, const MarkerCorners& corners, double pixel_sigma,
    MarkerPoseEstimate& out, MarkerPoseSolver solver = MarkerPoseSolver::IppeSquareRefined) {
  out.corners = corners;
  if (checkMarkerCorners(corners) != MarkerCovarianceStatus::Ok) {
    return MarkerPoseStatus::DegenerateCorners;
  }
  const cv::Matx33d Kcv(K.fx, 0.0, K.cx, 0.0, K.fy, K.cy, 0.0, 0.0, 1.0);
  std::vector<cv::Point2d> img(4);
  for (int i = 0; i < 4; ++i) img[i] = cv::Point2d(corners(2 * i), corners(2 * i + 1));
  bool distorted = false;
  for (double d : K.distortion) distorted = distorted || d != 0.0;
  if (distorted) {
    const cv::Mat D(1, 5, CV_64F, const_cast<double*>(K.distortion.data()));
    std::vector<cv::Point2d> ideal;
    cv::undistortPoints(img, ideal, Kcv, D, cv::noArray(), Kcv);
    img = ideal;
  }
  for (int i = 0; i < 4; ++i) {
    out.corners_ideal(2 * i) = img[i].x;
    out.corners_ideal(2 * i + 1) = img[i].y;
  }
  const double h = 0.5 * marker_size;
  const std::vector<cv::Point3d> obj = {{-h, h, 0.0}, {h, h, 0.0}, {h, -h, 0.0}, {-h, -h, 0.0}};
  cv::Vec3d rvec, tvec;
  bool ok = false;
  try {
    ok = cv::solvePnP(obj, img, Kcv, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_IPPE_SQUARE);
    if (ok && solver == MarkerPoseSolver::IppeSquareRefined) {
      cv::solvePnPRefineLM(obj, img, Kcv, cv::noArray(), rvec, tvec);
    }
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok || !std::isfinite(tvec[0]) || !std::isfinite(tvec[1]) || !std::isfinite(tvec[2]) ||
      !std::isfinite(rvec[0]) || !std::isfinite(rvec[1]) || !std::isfinite(rvec[2]) ||
      !(tvec[2] > 0.0)) {
    return MarkerPoseStatus::PnpFailed;
  }
  cv::Matx33d Rcv;
  cv::Rodrigues(rvec, Rcv);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.R_CM(r, c) = Rcv(r, c);
    out.t_CM(r) = tvec[r];
  }
  MarkerCorners reproj;
  if (markerCornerProjection(K, marker_size, out.R_CM, out.t_CM, reproj) ==
      MarkerCovarianceStatus::Ok) {
    out.reprojection_rms = std::sqrt((reproj - out.corners_ideal).squaredNorm() / 4.0);
  }
  out.covariance_status = markerCovariance(K, marker_size, out.R_CM, out.t_CM, pixel_sigma,
                                           MarkerCovarianceModel::Paper, out.Sigma_paper);
  if (out.covariance_status == MarkerCovarianceStatus::Ok) {
    out.covariance_status =
        markerCovariance(K, marker_size, out.R_CM, out.t_CM, pixel_sigma,
                         MarkerCovarianceModel::FullMarginal, out.Sigma_marginal);
  }
  return out.covariance_status == MarkerCovarianceStatus::Ok ? MarkerPoseStatus::Ok
                                                             : MarkerPoseStatus::CovarianceFailed;
}

}  // namespace pnmpc
