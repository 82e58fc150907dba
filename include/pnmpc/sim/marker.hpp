// Markers of the simulated scene: static, moving at constant velocity, or back and forth.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <string>

namespace pnmpc::sim {

enum class MarkerMotion { Static, ConstantVelocity, BackAndForth };

/// An ArUco marker: its centre moves, its orientation is fixed. The marker frame has z along the
/// outward normal (towards the cameras that can see it), OpenCV's convention.
struct MarkerConfig {
  std::string name;
  int id = 0;
  double size = 0.2;  ///< side of the black square [m]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_WM = Eigen::Matrix3d::Identity();
  MarkerMotion motion = MarkerMotion::Static;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();   ///< ConstantVelocity: [m/s]
  Eigen::Vector3d amplitude = Eigen::Vector3d::Zero();  ///< BackAndForth: p + A sin(2 pi t / T)
  double period = 1.0;                                  ///< BackAndForth: T [s]

  Eigen::Vector3d positionAt(double t) const noexcept {
    switch (motion) {
      case MarkerMotion::ConstantVelocity:
        return position + t * velocity;
      case MarkerMotion::BackAndForth:
        return position + std::sin(2.0 * 3.14159265358979323846 * t / period) * amplitude;
      default:
        return position;
    }
  }
  Eigen::Vector3d velocityAt(double t) const noexcept {
    switch (motion) {
      case MarkerMotion::ConstantVelocity:
        return velocity;
      case MarkerMotion::BackAndForth: {
        const double w = 2.0 * 3.14159265358979323846 / period;
        return w * std::cos(w * t) * amplitude;
      }
      default:
        return Eigen::Vector3d::Zero();
    }
  }
};

/// Marker orientation from its outward normal: z_M = n; x_M is the world x (or y when n is
/// along x) projected onto the marker plane.
inline Eigen::Matrix3d markerRotationFromNormal(const Eigen::Vector3d& normal) {
  const Eigen::Vector3d z = normal.normalized();
  Eigen::Vector3d ref = std::abs(z.x()) > 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
  Eigen::Vector3d x = (ref - ref.dot(z) * z).normalized();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

}  // namespace pnmpc::sim
