// Perception cost terms of (6): c_beta, the cosine of the angle between the feature direction
// and the optical axis, and its time derivative, with their Jacobians. Templates only through an
// unused defaulted parameter, as in feature_kinematics.hpp: compiled only where called.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace pnmpc {

enum class PerceptionStatus { Ok, Degenerate };

/// Smallest |s| (metres) for which the perception terms are defined.
inline constexpr double kMinFeatureDistance = 1e-9;

/// c_beta = s_z / |s|. J_c_s (optional): 1x3. Degenerate (c = 0, J = 0) when |s| is below
/// kMinFeatureDistance or s is not finite.
template <int = 0>
PerceptionStatus cosBeta(const Eigen::Vector3d& s, double& c,
                         Eigen::RowVector3d* J_c_s = nullptr) noexcept {
  const double n = s.norm();
  if (!std::isfinite(n) || n < kMinFeatureDistance) {
    c = 0.0;
    if (J_c_s != nullptr) J_c_s->setZero();
    return PerceptionStatus::Degenerate;
  }
  c = s.z() / n;
  if (J_c_s != nullptr) {
    *J_c_s = (-c / (n * n)) * s.transpose();
    (*J_c_s)(2) += 1.0 / n;
  }
  return PerceptionStatus::Ok;
}

/// d/dt c_beta = s_dot_z / |s| - s_z (s . s_dot) / |s|^3. J_cd_s, J_cd_sdot (optional): 1x3.
template <int = 0>
PerceptionStatus cosBetaRate(const Eigen::Vector3d& s, const Eigen::Vector3d& s_dot, double& c_dot,
                             Eigen::RowVector3d* J_cd_s = nullptr,
                             Eigen::RowVector3d* J_cd_sdot = nullptr) noexcept {
  const double n = s.norm();
  if (!std::isfinite(n) || n < kMinFeatureDistance || !s_dot.allFinite()) {
    c_dot = 0.0;
    if (J_cd_s != nullptr) J_cd_s->setZero();
    if (J_cd_sdot != nullptr) J_cd_sdot->setZero();
    return PerceptionStatus::Degenerate;
  }
  const double n2 = n * n;
  const double n3 = n2 * n;
  const double d = s.dot(s_dot);
  c_dot = s_dot.z() / n - s.z() * d / n3;
  if (J_cd_sdot != nullptr) {
    *J_cd_sdot = (-s.z() / n3) * s.transpose();
    (*J_cd_sdot)(2) += 1.0 / n;
  }
  if (J_cd_s != nullptr) {
    *J_cd_s = (3.0 * s.z() * d / (n3 * n2) - s_dot.z() / n3) * s.transpose();
    J_cd_s->noalias() -= (s.z() / n3) * s_dot.transpose();
    (*J_cd_s)(2) -= d / n3;
  }
  return PerceptionStatus::Ok;
}

}  // namespace pnmpc
