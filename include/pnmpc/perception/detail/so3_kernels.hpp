// Small SO(3) kernels used by the perception headers (hat map, exponential, right Jacobian).
// Kept in pnmpc::detail so that the perception layer depends on Eigen alone.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace pnmpc::detail {

/// [v]x, the skew-symmetric matrix with [v]x a = v x a.
inline Eigen::Matrix3d hat3(const Eigen::Vector3d& v) noexcept {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

/// Exp: so(3) -> SO(3) (Rodrigues), with a Taylor branch near zero.
inline Eigen::Matrix3d expSO3(const Eigen::Vector3d& phi) noexcept {
  const double t2 = phi.squaredNorm();
  const Eigen::Matrix3d K = hat3(phi);
  double a, b;
  if (t2 < 1e-12) {
    a = 1.0 - t2 / 6.0;
    b = 0.5 - t2 / 24.0;
  } else {
    const double t = std::sqrt(t2);
    a = std::sin(t) / t;
    b = (1.0 - std::cos(t)) / t2;
  }
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  R.noalias() += a * K;
  R.noalias() += b * (K * K);
  return R;
}

/// Right Jacobian of SO(3): Exp(phi + d) = Exp(phi) Exp(Jr(phi) d) + O(|d|^2).
inline Eigen::Matrix3d rightJacobianSO3(const Eigen::Vector3d& phi) noexcept {
  const double t2 = phi.squaredNorm();
  const Eigen::Matrix3d K = hat3(phi);
  double a, b;
  if (t2 < 1e-10) {
    a = 0.5 - t2 / 24.0;
    b = 1.0 / 6.0 - t2 / 120.0;
  } else {
    const double t = std::sqrt(t2);
    a = (1.0 - std::cos(t)) / t2;
    b = (t - std::sin(t)) / (t2 * t);
  }
  Eigen::Matrix3d J = Eigen::Matrix3d::Identity();
  J.noalias() -= a * K;
  J.noalias() += b * (K * K);
  return J;
}

}  // namespace pnmpc::detail
