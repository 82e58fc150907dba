// One camera-feature pair's filters: three feature EKFs (8)-(9) run side by side on the same
// measurements, fed with the marker covariance of (13), with a constant isotropic covariance, and
// with the full marginal, so that the run measures what the covariance propagation buys
// (Table I). The motion model is static or constant-velocity (moving markers).
#pragma once

#include <Eigen/Core>
#include <array>

#include "pnmpc/perception/feature_ekf.hpp"

namespace pnmpc::sim {

enum class FilterVariant { Paper = 0, Isotropic = 1, Marginal = 2 };

/// Invariant: exactly one of the two filter families is used, chosen at construction.
class FeatureTracker {
 public:
  FeatureTracker(const FeatureEkfConfig& config, bool constant_velocity, double isotropic_std)
      : cv_(constant_velocity),
        iso_(Eigen::Matrix3d::Identity() * isotropic_std * isotropic_std),
        s_{FeatureEkf<FeatureMotionModel::Static>(config),
           FeatureEkf<FeatureMotionModel::Static>(config),
           FeatureEkf<FeatureMotionModel::Static>(config)},
        c_{FeatureEkf<FeatureMotionModel::ConstantVelocity>(config),
           FeatureEkf<FeatureMotionModel::ConstantVelocity>(config),
           FeatureEkf<FeatureMotionModel::ConstantVelocity>(config)} {}

  void predict(double dt, const Eigen::Vector3d& v_c, const Eigen::Vector3d& w_c,
               const Eigen::Matrix<double, 6, 6>& Sigma_u) {
    for (int k = 0; k < 3; ++k) {
      if (cv_) {
        if (c_[k].initialized()) c_[k].predict(dt, v_c, w_c, Sigma_u);
      } else if (s_[k].initialized()) {
        s_[k].predict(dt, v_c, w_c, Sigma_u);
      }
    }
  }

  /// One detection z with its two covariances; each filter initialises or updates.
  void update(const Eigen::Vector3d& z, const Eigen::Matrix3d& Sigma_paper,
              const Eigen::Matrix3d& Sigma_marginal) {
    const Eigen::Matrix3d* S[3] = {&Sigma_paper, &iso_, &Sigma_marginal};
    for (int k = 0; k < 3; ++k) {
      if (cv_) {
        if (c_[k].trackState() == TrackState::Tracking) {
          c_[k].update(z, *S[k]);
        } else {
          c_[k].initialize(z, *S[k]);
        }
      } else if (s_[k].trackState() == TrackState::Tracking) {
        s_[k].update(z, *S[k]);
      } else {
        s_[k].initialize(z, *S[k]);
      }
    }
  }

  bool tracking(FilterVariant v) const noexcept {
    const int k = static_cast<int>(v);
    return (cv_ ? c_[k].trackState() : s_[k].trackState()) == TrackState::Tracking;
  }
  Eigen::Vector3d position(FilterVariant v) const noexcept {
    const int k = static_cast<int>(v);
    return cv_ ? c_[k].position() : s_[k].position();
  }
  /// Feature velocity in the camera frame (zero for the static model).
  Eigen::Vector3d velocity(FilterVariant v) const noexcept {
    const int k = static_cast<int>(v);
    return cv_ ? Eigen::Vector3d(c_[k].state().tail<3>()) : Eigen::Vector3d::Zero();
  }

 private:
  bool cv_;
  Eigen::Matrix3d iso_;
  std::array<FeatureEkf<FeatureMotionModel::Static>, 3> s_;
  std::array<FeatureEkf<FeatureMotionModel::ConstantVelocity>, 3> c_;
};

}  // namespace pnmpc::sim
