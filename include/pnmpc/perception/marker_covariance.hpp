// ArUco marker position covariance from the pixel noise of its four corners, eqs. (10)-(16).
//
// The corners x_i = [±l/2 ±l/2 0] (marker frame, OpenCV/IPPE_SQUARE order: top-left, top-right,
// bottom-right, bottom-left) project to c_i = pix(K (R_CM x_i + t_CM)) (14)-(15). With the
// rotation perturbed on the right, R_CM <- R_CM Exp(dtheta), the 8x6 Jacobian of the stacked
// corners in [dt dtheta] is (16): J_i = J_pix K [I, -R_CM [x_i]x].
//
// Two covariances of t_CM under Sigma_c = sigma^2 I_8 (10):
//  - Paper (13):        Sigma_M = sigma^2 (J_M^T J_M)^-1, J_M the first three columns of J.
//                       It is the covariance of t *given the rotation*: it ignores that the
//                       rotation is estimated from the same corners.
//  - FullMarginal:      the translation block of sigma^2 (J^T J)^-1, the first-order covariance
//                       of the translation that PnP actually returns. Always >= the paper's.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <cmath>

#include "pnmpc/perception/camera.hpp"
#include "pnmpc/perception/detail/so3_kernels.hpp"

namespace pnmpc {

enum class MarkerCovarianceModel { Paper, FullMarginal };

enum class MarkerCovarianceStatus {
  Ok,
  InvalidInput,  ///< non-finite pose, marker size <= 0 or sigma < 0
  BehindCamera,  ///< a corner at depth <= 0
  Degenerate     ///< the corner Jacobian is rank deficient (e.g. marker seen edge-on)
};

using MarkerCorners = Eigen::Matrix<double, 8, 1>;
using MarkerCornerJacobian = Eigen::Matrix<double, 8, 6>;

/// Corner i (0..3) of a square marker of side l in its own frame (OpenCV order).
inline Eigen::Vector3d markerCorner(double l, int i) noexcept {
  const double h = 0.5 * l;
  switch (i) {
    case 0:
      return {-h, h, 0.0};
    case 1:
      return {h, h, 0.0};
    case 2:
      return {h, -h, 0.0};
    default:
      return {-h, -h, 0.0};
  }
}

/// Stacked pixel corners [u1 v1 ... u4 v4] (14) and, optionally, their 8x6 Jacobian (16) in
/// [dt dtheta] of the marker pose (R_CM, t_CM) in the camera frame.
inline MarkerCovarianceStatus markerCornerProjection(
    const CameraIntrinsics& K, double marker_size, const Eigen::Matrix3d& R_CM,
    const Eigen::Vector3d& t_CM, MarkerCorners& corners,
    MarkerCornerJacobian* J_c_T = nullptr) noexcept {
  if (!(marker_size > 0.0) || !std::isfinite(marker_size) || !R_CM.allFinite() ||
      !t_CM.allFinite()) {
    return MarkerCovarianceStatus::InvalidInput;
  }
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d x = markerCorner(marker_size, i);
    const Eigen::Vector3d P = R_CM * x + t_CM;
    if (!(P.z() > Camera::kMinDepth)) return MarkerCovarianceStatus::BehindCamera;
    const double iz = 1.0 / P.z();
    corners(2 * i) = K.fx * P.x() * iz + K.cx;
    corners(2 * i + 1) = K.fy * P.y() * iz + K.cy;
    if (J_c_T != nullptr) {
      Eigen::Matrix<double, 2, 3> J_c_P;  // (16c) with K folded in
      J_c_P << K.fx * iz, 0.0, -K.fx * P.x() * iz * iz, 0.0, K.fy * iz, -K.fy * P.y() * iz * iz;
      J_c_T->block<2, 3>(2 * i, 0) = J_c_P;                                        // (16b) I
      J_c_T->block<2, 3>(2 * i, 3).noalias() = -J_c_P * (R_CM * detail::hat3(x));  // -R[x]x
    }
  }
  return MarkerCovarianceStatus::Ok;
}

/// Sanity test of four measured pixel corners before PnP: finite, pairwise at least
/// min_separation pixels apart, a strictly convex quadrilateral (either orientation) with area
/// at least min_separation^2. Degenerate otherwise (collinear, coincident, self-crossing).
inline MarkerCovarianceStatus checkMarkerCorners(const MarkerCorners& c,
                                                 double min_separation = 1.0) noexcept {
  if (!c.allFinite()) return MarkerCovarianceStatus::InvalidInput;
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) {
      if ((c.segment<2>(2 * i) - c.segment<2>(2 * j)).norm() < min_separation) {
        return MarkerCovarianceStatus::Degenerate;
      }
    }
  }
  int positive = 0;
  int negative = 0;
  double area2 = 0.0;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2d a = c.segment<2>(2 * i);
    const Eigen::Vector2d b = c.segment<2>(2 * ((i + 1) % 4));
    const Eigen::Vector2d d = c.segment<2>(2 * ((i + 2) % 4));
    const double cross = (b - a).x() * (d - b).y() - (b - a).y() * (d - b).x();
    positive += cross > 0.0 ? 1 : 0;
    negative += cross < 0.0 ? 1 : 0;
    area2 += a.x() * b.y() - a.y() * b.x();
  }
  if (!(positive == 4 || negative == 4)) return MarkerCovarianceStatus::Degenerate;
  if (!(0.5 * std::abs(area2) >= min_separation * min_separation)) {
    return MarkerCovarianceStatus::Degenerate;
  }
  return MarkerCovarianceStatus::Ok;
}

/// Covariance of the marker position t_CM for isotropic corner noise sigma (pixels), by the
/// paper's formula (13) or the full marginal. Never returns NaN: on any status other than Ok,
/// Sigma_M is left untouched.
inline MarkerCovarianceStatus markerCovariance(const CameraIntrinsics& K, double marker_size,
                                               const Eigen::Matrix3d& R_CM,
                                               const Eigen::Vector3d& t_CM, double sigma,
                                               MarkerCovarianceModel model,
                                               Eigen::Matrix3d& Sigma_M) noexcept {
  if (!(sigma >= 0.0) || !std::isfinite(sigma)) return MarkerCovarianceStatus::InvalidInput;
  MarkerCorners c;
  MarkerCornerJacobian J;
  const MarkerCovarianceStatus st = markerCornerProjection(K, marker_size, R_CM, t_CM, c, &J);
  if (st != MarkerCovarianceStatus::Ok) return st;
  // Scale-free rank test on the normal matrix: columns are scaled to unit norm first so that
  // the metre and radian blocks are comparable.
  Eigen::Matrix<double, 6, 1> scale = J.colwise().norm().transpose();
  if (!(scale.minCoeff() > 0.0)) return MarkerCovarianceStatus::Degenerate;
  scale = scale.cwiseInverse();
  const Eigen::Matrix<double, 8, 6> Js = J * scale.asDiagonal();
  const Eigen::Matrix<double, 6, 6> N = Js.transpose() * Js;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(N);
  const Eigen::Matrix<double, 6, 1> ev = eig.eigenvalues();
  constexpr double kMinRcond = 1e-12;
  if (eig.info() != Eigen::Success || !(ev(0) > kMinRcond * ev(5))) {
    return MarkerCovarianceStatus::Degenerate;
  }
  const double s2 = sigma * sigma;
  if (model == MarkerCovarianceModel::Paper) {
    const Eigen::Matrix3d Nt = N.topLeftCorner<3, 3>();
    const Eigen::Matrix3d Nt_inv = Nt.llt().solve(Eigen::Matrix3d::Identity());
    Sigma_M = s2 * scale.head<3>().asDiagonal() * Nt_inv * scale.head<3>().asDiagonal();
  } else {
    const Eigen::Matrix<double, 6, 6> N_inv =
        eig.eigenvectors() * ev.cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
    Sigma_M = s2 * scale.head<3>().asDiagonal() * N_inv.topLeftCorner<3, 3>() *
              scale.head<3>().asDiagonal();
  }
  Sigma_M = 0.5 * (Sigma_M + Sigma_M.transpose()).eval();
  if (!Sigma_M.allFinite()) return MarkerCovarianceStatus::Degenerate;
  return MarkerCovarianceStatus::Ok;
}

}  // namespace pnmpc
