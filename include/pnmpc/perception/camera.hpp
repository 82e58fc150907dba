// Pinhole camera: intrinsics, body-to-camera extrinsics, image size, projection and the FoV.
// Conventions: camera frame z optical axis, x right, y down (OpenCV); R_BC holds the camera
// axes in the body frame, p_BC the camera origin in the body frame.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "pnmpc/perception/fov.hpp"

namespace pnmpc {

/// Pinhole intrinsics K = [fx 0 cx; 0 fy cy; 0 0 1], image size, and OpenCV distortion
/// coefficients (k1 k2 p1 p2 k3). The Eigen projection below is the ideal pinhole; the
/// distortion is handed to OpenCV (solvePnP, the synthetic renderer).
struct CameraIntrinsics {
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  int width = 0;
  int height = 0;
  std::array<double, 5> distortion{};

  Eigen::Matrix3d K() const noexcept {
    Eigen::Matrix3d k;
    k << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
    return k;
  }
};

/// Pose of the camera in the body frame.
struct CameraExtrinsics {
  Eigen::Matrix3d R_BC = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_BC = Eigen::Vector3d::Zero();
};

/// Everything that defines one onboard camera. The FoV half-angles are taken from the image
/// and the focal lengths (tan a_h = min(cx, width - cx) / fx, the tighter side when the
/// principal point is off-centre; same for a_v) unless given (> 0); fov_margin (rad) is then
/// subtracted from both half-angles.
struct CameraConfig {
  CameraIntrinsics intrinsics;
  CameraExtrinsics extrinsics;
  double fov_half_angle_h = 0.0;
  double fov_half_angle_v = 0.0;
  double fov_margin = 0.0;
};

enum class ProjectionStatus { Ok, BehindCamera, NonFinite };

namespace detail {

inline void requireCamera(bool ok, const std::string& field, const std::string& rule) {
  if (!ok) throw std::invalid_argument("CameraConfig: " + field + " " + rule);
}

inline FieldOfView makeFov(const CameraConfig& c) {
  const CameraIntrinsics& in = c.intrinsics;
  requireCamera(std::isfinite(in.fx) && in.fx > 0.0, "intrinsics.fx", "must be finite and > 0");
  requireCamera(std::isfinite(in.fy) && in.fy > 0.0, "intrinsics.fy", "must be finite and > 0");
  requireCamera(in.width > 0, "intrinsics.width", "must be > 0");
  requireCamera(in.height > 0, "intrinsics.height", "must be > 0");
  requireCamera(std::isfinite(in.cx) && in.cx > 0.0 && in.cx < in.width, "intrinsics.cx",
                "must lie in (0, width)");
  requireCamera(std::isfinite(in.cy) && in.cy > 0.0 && in.cy < in.height, "intrinsics.cy",
                "must lie in (0, height)");
  for (double d : in.distortion) {
    requireCamera(std::isfinite(d), "intrinsics.distortion", "must be finite");
  }
  const Eigen::Matrix3d& R = c.extrinsics.R_BC;
  requireCamera(R.allFinite() && (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
                    R.determinant() > 0.0,
                "extrinsics.R_BC", "must be a rotation matrix (orthonormal, det +1)");
  requireCamera(c.extrinsics.p_BC.allFinite(), "extrinsics.p_BC", "must be finite");
  requireCamera(std::isfinite(c.fov_margin) && c.fov_margin >= 0.0, "fov_margin",
                "must be finite and >= 0 rad");
  requireCamera(std::isfinite(c.fov_half_angle_h) && c.fov_half_angle_h >= 0.0 &&
                    c.fov_half_angle_h < 1.5707963267948966,
                "fov_half_angle_h", "must be 0 (from the image) or in (0, pi/2) rad");
  requireCamera(std::isfinite(c.fov_half_angle_v) && c.fov_half_angle_v >= 0.0 &&
                    c.fov_half_angle_v < 1.5707963267948966,
                "fov_half_angle_v", "must be 0 (from the image) or in (0, pi/2) rad");
  const double ah = c.fov_half_angle_h > 0.0 ? c.fov_half_angle_h
                                             : std::atan(std::min(in.cx, in.width - in.cx) / in.fx);
  const double av = c.fov_half_angle_v > 0.0
                        ? c.fov_half_angle_v
                        : std::atan(std::min(in.cy, in.height - in.cy) / in.fy);
  requireCamera(ah - c.fov_margin > 0.0, "fov_margin",
                "must be smaller than the horizontal half-angle " + std::to_string(ah) + " rad");
  requireCamera(av - c.fov_margin > 0.0, "fov_margin",
                "must be smaller than the vertical half-angle " + std::to_string(av) + " rad");
  return FieldOfView(ah - c.fov_margin, av - c.fov_margin);
}

}  // namespace detail

/// One calibrated camera rigidly attached to the body.
/// Invariant: fx, fy > 0, principal point inside the image, R_BC a rotation, FoV valid.
class Camera {
 public:
  using Matrix23 = Eigen::Matrix<double, 2, 3>;

  /// Validates the configuration; throws std::invalid_argument naming the offending field.
  explicit Camera(const CameraConfig& config) : config_(config), fov_(detail::makeFov(config)) {}

  const CameraIntrinsics& intrinsics() const noexcept { return config_.intrinsics; }
  const CameraExtrinsics& extrinsics() const noexcept { return config_.extrinsics; }
  const FieldOfView& fov() const noexcept { return fov_; }
  const CameraConfig& config() const noexcept { return config_; }

  /// Ideal pinhole projection of s (camera frame) to pixels, (14)-(15):
  /// u = fx x/z + cx, v = fy y/z + cy. J_px_s (optional) receives d[u v]/ds.
  ProjectionStatus project(const Eigen::Vector3d& s, Eigen::Vector2d& px,
                           Matrix23* J_px_s = nullptr) const noexcept {
    if (!s.allFinite()) return ProjectionStatus::NonFinite;
    if (!(s.z() > kMinDepth)) return ProjectionStatus::BehindCamera;
    const CameraIntrinsics& in = config_.intrinsics;
    const double iz = 1.0 / s.z();
    px << in.fx * s.x() * iz + in.cx, in.fy * s.y() * iz + in.cy;
    if (J_px_s != nullptr) {
      *J_px_s << in.fx * iz, 0.0, -in.fx * s.x() * iz * iz, 0.0, in.fy * iz,
          -in.fy * s.y() * iz * iz;
    }
    return ProjectionStatus::Ok;
  }

  /// True when the pixel lies inside the image [0, width) x [0, height).
  bool inImage(const Eigen::Vector2d& px) const noexcept {
    return px.x() >= 0.0 && px.y() >= 0.0 && px.x() < config_.intrinsics.width &&
           px.y() < config_.intrinsics.height;
  }

  /// The pyramidal FoV test (5) with the configured half-angles and margin.
  bool isVisible(const Eigen::Vector3d& s) const noexcept {
    return s.allFinite() && fov_.contains(s);
  }

  /// Smallest depth accepted by project(), metres.
  static constexpr double kMinDepth = 1e-9;

 private:
  CameraConfig config_;
  FieldOfView fov_;
};

}  // namespace pnmpc
