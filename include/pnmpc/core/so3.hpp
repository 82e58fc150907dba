// Rotation helpers on unit quaternions stored as Eigen 4-vectors [w x y z] (Hamilton convention,
// q rotates body to world). The tangent perturbation is body-frame: q <- q ⊗ Exp(dtheta).
// The helpers are function templates with an unused defaulted parameter (`template <int = 0>`)
// so that only a unit that calls one compiles its Eigen expressions: as inline functions every
// unit that included this header instantiated all of them (about 1 CPU-s of GCC -O2 each).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace pnmpc {

using Quat = Eigen::Matrix<double, 4, 1>;  ///< [w x y z]

/// [v]x such that skew(v) * w = v.cross(w).
template <int = 0>
Eigen::Matrix3d skew(const Eigen::Vector3d& v) noexcept {
  Eigen::Matrix3d S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

/// Hamilton product a ⊗ b.
template <int = 0>
Quat quatMultiply(const Quat& a, const Quat& b) noexcept {
  Quat c;
  c(0) = a(0) * b(0) - a.tail<3>().dot(b.tail<3>());
  c.tail<3>() = a(0) * b.tail<3>() + b(0) * a.tail<3>() + a.tail<3>().cross(b.tail<3>());
  return c;
}

template <int = 0>
Quat quatConjugate(const Quat& q) noexcept {
  Quat c;
  c << q(0), -q(1), -q(2), -q(3);
  return c;
}

template <int = 0>
Quat quatIdentity() noexcept {
  return Quat(1.0, 0.0, 0.0, 0.0);
}

/// R(q) written as the homogeneous quadratic (w² - |v|²) I + 2 v vᵀ + 2 w [v]x, so it is also
/// defined (and smooth) slightly off the unit sphere, as an integrator's stages need. Entry by
/// entry: as an expression of 3 x 3 temporaries it cost several times as many instructions, and
/// the linearisation takes it about ten times per node (forced inline: GCC kept it a call).
template <int = 0>
EIGEN_STRONG_INLINE Eigen::Matrix3d quatToRotation(const Quat& q) noexcept {
  const double w = q(0), x = q(1), y = q(2), z = q(3);
  const double ww = w * w, xx = x * x, yy = y * y, zz = z * z;
  const double xy = x * y, xz = x * z, yz = y * z, wx = w * x, wy = w * y, wz = w * z;
  Eigen::Matrix3d R;
  R(0, 0) = ww + xx - yy - zz;
  R(1, 1) = ww - xx + yy - zz;
  R(2, 2) = ww - xx - yy + zz;
  R(0, 1) = 2.0 * (xy - wz);
  R(1, 0) = 2.0 * (xy + wz);
  R(0, 2) = 2.0 * (xz + wy);
  R(2, 0) = 2.0 * (xz - wy);
  R(1, 2) = 2.0 * (yz - wx);
  R(2, 1) = 2.0 * (yz + wx);
  return R;
}

/// Exp: R^3 -> S^3, the unit quaternion of the rotation vector theta.
template <int = 0>
Quat quatExp(const Eigen::Vector3d& theta) noexcept {
  const double angle = theta.norm();
  Quat q;
  if (angle < 1e-8) {
    q << 1.0 - angle * angle / 8.0, 0.5 * theta;
  } else {
    q << std::cos(0.5 * angle), std::sin(0.5 * angle) / angle * theta;
  }
  return q;
}

/// Log: S^3 -> R^3 with the shortest rotation (q and -q give the same result).
template <int = 0>
Eigen::Vector3d quatLog(const Quat& q_in) noexcept {
  const Quat q = q_in(0) < 0.0 ? Quat(-q_in) : q_in;
  const double vn = q.tail<3>().norm();
  if (vn < 1e-8) return (2.0 / q(0)) * q.tail<3>();
  return (2.0 * std::atan2(vn, q(0)) / vn) * q.tail<3>();
}

namespace detail {
/// c0 I + c1 [t]x + c2 [t]x^2 for a rotation vector t, with [t]x^2 = t t' - |t|^2 I entry by
/// entry (the product of two 3 x 3 temporaries was most of the Jacobians' cost).
template <int = 0>
Eigen::Matrix3d so3Polynomial(const Eigen::Vector3d& t, double c0, double c1, double c2) noexcept {
  const double d = c0 - c2 * t.squaredNorm();
  Eigen::Matrix3d M;
  M(0, 0) = d + c2 * t.x() * t.x();
  M(1, 1) = d + c2 * t.y() * t.y();
  M(2, 2) = d + c2 * t.z() * t.z();
  const double xy = c2 * t.x() * t.y(), xz = c2 * t.x() * t.z(), yz = c2 * t.y() * t.z();
  M(0, 1) = xy - c1 * t.z();
  M(1, 0) = xy + c1 * t.z();
  M(0, 2) = xz + c1 * t.y();
  M(2, 0) = xz - c1 * t.y();
  M(1, 2) = yz - c1 * t.x();
  M(2, 1) = yz + c1 * t.x();
  return M;
}
}  // namespace detail

/// Inverse of the right Jacobian of SO(3): dLog(R Exp(d))/dd at d = 0 for theta = Log(R).
template <int = 0>
Eigen::Matrix3d rightJacobianInverse(const Eigen::Vector3d& theta) noexcept {
  const double a = theta.norm();
  if (a < 1e-6) return detail::so3Polynomial(theta, 1.0, 0.5, 1.0 / 12.0);
  // (1 + cos a) / (2 a sin a) written as cot(a/2) / (2a): finite up to a = pi.
  const double c = 1.0 / (a * a) - std::cos(0.5 * a) / (2.0 * a * std::sin(0.5 * a));
  return detail::so3Polynomial(theta, 1.0, 0.5, c);
}

/// Right Jacobian of SO(3): Exp(theta + d) ≈ Exp(theta) Exp(Jr(theta) d).
template <int = 0>
Eigen::Matrix3d rightJacobian(const Eigen::Vector3d& theta) noexcept {
  const double a = theta.norm();
  if (a < 1e-6) return detail::so3Polynomial(theta, 1.0, -0.5, 1.0 / 6.0);
  return detail::so3Polynomial(theta, 1.0, -(1.0 - std::cos(a)) / (a * a),
                               (a - std::sin(a)) / (a * a * a));
}

}  // namespace pnmpc
