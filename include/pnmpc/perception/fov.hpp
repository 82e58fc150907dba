// Pyramidal field of view, eqs. (5), (7g)-(7h), in the smooth multiplied form used by the OCP.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace pnmpc {

/// A pyramidal FoV around the optical axis z of a camera frame (x right, y down).
/// Invariant: 0 < tan_h_, 0 < tan_v_ (half-angles strictly inside (0, pi/2)).
class FieldOfView {
 public:
  static constexpr int kNumRows = 4;
  using Rows = Eigen::Matrix<double, kNumRows, 1>;
  using RowsJacobian = Eigen::Matrix<double, kNumRows, 3>;

  /// Half-angles in radians, each in (0, pi/2). Throws std::invalid_argument naming the field.
  FieldOfView(double half_angle_h, double half_angle_v)
      : tan_h_(checkedTan(half_angle_h, "half_angle_h")),
        tan_v_(checkedTan(half_angle_v, "half_angle_v")) {}

  double tanHalfAngleH() const noexcept { return tan_h_; }
  double tanHalfAngleV() const noexcept { return tan_v_; }
  double halfAngleH() const noexcept { return std::atan(tan_h_); }
  double halfAngleV() const noexcept { return std::atan(tan_v_); }

  /// The four rows of (7g)-(7h) in multiplied form, feasible when <= 0:
  ///   [ x - tan_h z;  -x - tan_h z;  y - tan_v z;  -y - tan_v z ].
  /// For z > 0 they are exactly (5); together they also imply z >= 0 (feature in front).
  /// J_rows_s (optional) receives their (constant) 4x3 Jacobian in s = [x y z].
  void rows(const Eigen::Vector3d& s, Rows& out, RowsJacobian* J_rows_s = nullptr) const noexcept {
    out << s.x() - tan_h_ * s.z(), -s.x() - tan_h_ * s.z(), s.y() - tan_v_ * s.z(),
        -s.y() - tan_v_ * s.z();
    if (J_rows_s != nullptr) {
      *J_rows_s << 1.0, 0.0, -tan_h_, -1.0, 0.0, -tan_h_, 0.0, 1.0, -tan_v_, 0.0, -1.0, -tan_v_;
    }
  }

  /// Largest normalised violation max(|x/z| - tan_h, |y/z| - tan_v); <= 0 means visible.
  /// A feature at z <= 0 gets +infinity.
  double violation(const Eigen::Vector3d& s) const noexcept {
    if (!(s.z() > 0.0)) return std::numeric_limits<double>::infinity();
    return std::max(std::abs(s.x() / s.z()) - tan_h_, std::abs(s.y() / s.z()) - tan_v_);
  }

  /// True when s is strictly in front of the camera and inside the pyramid (5).
  bool contains(const Eigen::Vector3d& s) const noexcept { return violation(s) <= 0.0; }

 private:
  static double checkedTan(double a, const char* field) {
    if (!(a > 0.0 && a < 1.5707963267948966)) {
      throw std::invalid_argument(std::string("FieldOfView: ") + field +
                                  " must be in (0, pi/2) rad, got " + std::to_string(a));
    }
    return std::tan(a);
  }

  double tan_h_;
  double tan_v_;
};

}  // namespace pnmpc
