// Feature EKF under intermittent measurements, Sec. IV-A, eqs. (8)-(9).
//
// State: the feature position s in the camera frame (8) (and, for moving targets, its velocity
// m due to the target's own motion, expressed in the camera frame). Prediction at control rate
// from the camera twist u = [v_c; omega_c] (9b) in the camera frame with covariance Sigma_u;
// update at camera rate with the measured position and its covariance Sigma_M (13).
//
// Continuous model (static target): s_dot = -v_c - omega_c x s. The paper's (9a) prints
// 1/dt and B = [I [s]x]; the signs follow from s = R_WC^T (p_M - p_C) for a world-fixed point.
// Discrete model over dt (zero-order hold on u): the camera moves by v_c dt, then turns by
// Exp(omega_c dt), so
//   s+ = Exp(omega_c dt)^T (s - v_c dt)                  (static)
//   s+ = Exp(omega_c dt)^T (s + (m - v_c) dt),  m+ = Exp(omega_c dt)^T m   (constant velocity)
// It agrees with the continuous model to first order and is exact for pure rotation or pure
// translation; predict() uses its exact Jacobians in state and input (transition()).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <stdexcept>
#include <string>

#include "pnmpc/perception/detail/so3_kernels.hpp"

namespace pnmpc {

enum class FeatureMotionModel { Static, ConstantVelocity };

/// Where the filter stands. Tracking: initialised and updated within lost_after seconds.
/// Lost: unseen longer than that (the estimate is still propagated, with its covariance).
enum class TrackState { Uninitialized, Tracking, Lost };

enum class FeatureEkfStatus {
  Ok,
  Initialized,        ///< first measurement (or first after Lost / too many rejections)
  Lost,               ///< predict(): propagated, but unseen longer than lost_after
  NotInitialized,     ///< predict() before any measurement: nothing done
  RejectedOutlier,    ///< update(): Mahalanobis gate failed, state unchanged
  RejectedNonFinite,  ///< a NaN/inf input: state unchanged
  RejectedInvalid,    ///< dt <= 0, or a covariance that is not symmetric positive (semi)definite
  NumericalFailure    ///< innovation covariance not positive definite: state unchanged
};

/// Chi-square quantiles with 3 degrees of freedom, for gate_nis.
inline constexpr double kChi2Dof3P95 = 7.8147;
inline constexpr double kChi2Dof3P99 = 11.3449;
inline constexpr double kChi2Dof3P999 = 16.2662;

struct FeatureEkfConfig {
  double lost_after = 1.5;              ///< s without an accepted update before Lost (> 0)
  double gate_nis = kChi2Dof3P999;      ///< NIS threshold (chi-square, 3 dof); inf disables gating
  int max_consecutive_rejections = 15;  ///< then the next measurement re-initialises (>= 1)
  double position_noise_density = 0.0;  ///< m^2/s, random walk on s (unmodelled motion)
  double acceleration_noise_density = 0.05;  ///< (m/s^2)^2/s on m (constant-velocity model)
  double initial_velocity_std = 0.5;         ///< m/s, prior on m at initialisation
};

/// Diagnostics of the last call.
struct FeatureEkfInfo {
  double nis = 0.0;                ///< normalised innovation squared of the last update
  int consecutive_rejections = 0;  ///< gated measurements since the last accepted one
  long updates_accepted = 0;
  long updates_rejected = 0;
};

/// Invariant: when initialised, x_ and P_ are finite and P_ is symmetric; nothing changes them
/// except an accepted predict()/update()/initialize().
template <FeatureMotionModel Model = FeatureMotionModel::Static>
class FeatureEkf {
 public:
  static constexpr int kNx = Model == FeatureMotionModel::Static ? 3 : 6;
  using State = Eigen::Matrix<double, kNx, 1>;
  using Covariance = Eigen::Matrix<double, kNx, kNx>;
  using InputCovariance = Eigen::Matrix<double, 6, 6>;
  using StateJacobian = Eigen::Matrix<double, kNx, kNx>;
  using InputJacobian = Eigen::Matrix<double, kNx, 6>;

  /// Throws std::invalid_argument naming the offending field.
  explicit FeatureEkf(const FeatureEkfConfig& config = {}) : config_(config) {
    require(std::isfinite(config.lost_after) && config.lost_after > 0.0, "lost_after",
            "must be finite and > 0 s");
    require(config.gate_nis > 0.0, "gate_nis", "must be > 0 (inf disables gating)");
    require(config.max_consecutive_rejections >= 1, "max_consecutive_rejections", "must be >= 1");
    require(std::isfinite(config.position_noise_density) && config.position_noise_density >= 0.0,
            "position_noise_density", "must be finite and >= 0");
    require(std::isfinite(config.acceleration_noise_density) &&
                config.acceleration_noise_density >= 0.0,
            "acceleration_noise_density", "must be finite and >= 0");
    require(std::isfinite(config.initial_velocity_std) && config.initial_velocity_std >= 0.0,
            "initial_velocity_std", "must be finite and >= 0");
    reset();
  }

  void reset() noexcept {
    x_.setZero();
    P_.setZero();
    track_ = TrackState::Uninitialized;
    time_since_update_ = 0.0;
    info_ = FeatureEkfInfo{};
  }

  /// The discrete transition f(x, u, dt) described at the top, with its exact Jacobians in the
  /// state and in u = [v_c; omega_c] (each optional).
  static void transition(const State& x, const Eigen::Vector3d& v_c, const Eigen::Vector3d& omega_c,
                         double dt, State& x_next, StateJacobian* J_f_x = nullptr,
                         InputJacobian* J_f_u = nullptr) noexcept {
    const Eigen::Vector3d phi = -dt * omega_c;
    const Eigen::Matrix3d Rt = detail::expSO3(phi);  // Exp(omega_c dt)^T
    Eigen::Vector3d a = x.template head<3>() - dt * v_c;
    if constexpr (kNx == 6) a.noalias() += dt * x.template tail<3>();
    x_next.template head<3>().noalias() = Rt * a;
    if constexpr (kNx == 6) x_next.template tail<3>().noalias() = Rt * x.template tail<3>();
    if (J_f_x != nullptr) {
      J_f_x->setZero();
      J_f_x->template block<3, 3>(0, 0) = Rt;
      if constexpr (kNx == 6) {
        J_f_x->template block<3, 3>(0, 3) = dt * Rt;
        J_f_x->template block<3, 3>(3, 3) = Rt;
      }
    }
    if (J_f_u != nullptr) {
      // d/domega [Exp(-omega dt) a] = dt Exp(-omega dt) [a]x Jr(-omega dt).
      const Eigen::Matrix3d Jr = detail::rightJacobianSO3(phi);
      J_f_u->setZero();
      J_f_u->template block<3, 3>(0, 0) = -dt * Rt;
      J_f_u->template block<3, 3>(0, 3).noalias() = dt * (Rt * detail::hat3(a)) * Jr;
      if constexpr (kNx == 6) {
        J_f_u->template block<3, 3>(3, 3).noalias() =
            dt * (Rt * detail::hat3(x.template tail<3>())) * Jr;
      }
    }
  }

  /// Starts (or restarts) the track at the measured position z with covariance Sigma_M.
  FeatureEkfStatus initialize(const Eigen::Vector3d& z, const Eigen::Matrix3d& Sigma_M) noexcept {
    if (!z.allFinite() || !Sigma_M.allFinite()) return FeatureEkfStatus::RejectedNonFinite;
    if (!isCovariance(Sigma_M)) return FeatureEkfStatus::RejectedInvalid;
    x_.setZero();
    x_.template head<3>() = z;
    P_.setZero();
    P_.template topLeftCorner<3, 3>() = 0.5 * (Sigma_M + Sigma_M.transpose());
    if constexpr (kNx == 6) {
      P_.template bottomRightCorner<3, 3>().diagonal().setConstant(config_.initial_velocity_std *
                                                                   config_.initial_velocity_std);
    }
    track_ = TrackState::Tracking;
    time_since_update_ = 0.0;
    info_.consecutive_rejections = 0;
    info_.nis = 0.0;
    return FeatureEkfStatus::Initialized;
  }

  /// Propagates over dt (> 0) with the camera twist (v_c, omega_c) in the camera frame and its
  /// 6x6 covariance Sigma_u (order [v_c; omega_c], symmetric with a non-negative diagonal):
  /// P <- F P F^T + G Sigma_u G^T + Q(dt).
  FeatureEkfStatus predict(double dt, const Eigen::Vector3d& v_c, const Eigen::Vector3d& omega_c,
                           const InputCovariance& Sigma_u) noexcept {
    if (!std::isfinite(dt) || !v_c.allFinite() || !omega_c.allFinite() || !Sigma_u.allFinite()) {
      return FeatureEkfStatus::RejectedNonFinite;
    }
    if (!(dt > 0.0) || !(Sigma_u.diagonal().minCoeff() >= 0.0) ||
        !((Sigma_u - Sigma_u.transpose()).cwiseAbs().maxCoeff() <=
          1e-9 * (1.0 + Sigma_u.cwiseAbs().maxCoeff()))) {
      return FeatureEkfStatus::RejectedInvalid;
    }
    if (track_ == TrackState::Uninitialized) return FeatureEkfStatus::NotInitialized;
    State x_next;
    StateJacobian F;
    InputJacobian G;
    transition(x_, v_c, omega_c, dt, x_next, &F, &G);
    Covariance P_next;
    P_next.noalias() = F * P_ * F.transpose();
    const Eigen::Matrix<double, kNx, 6> GS = G * Sigma_u;
    P_next.noalias() += GS * G.transpose();
    if constexpr (kNx == 3) {
      P_next.diagonal().array() += config_.position_noise_density * dt;
    } else {
      const double q = config_.acceleration_noise_density;
      P_next.template topLeftCorner<3, 3>().diagonal().array() +=
          config_.position_noise_density * dt + q * dt * dt * dt / 3.0;
      P_next.template topRightCorner<3, 3>().diagonal().array() += q * dt * dt / 2.0;
      P_next.template bottomLeftCorner<3, 3>().diagonal().array() += q * dt * dt / 2.0;
      P_next.template bottomRightCorner<3, 3>().diagonal().array() += q * dt;
    }
    if (!x_next.allFinite() || !P_next.allFinite()) return FeatureEkfStatus::NumericalFailure;
    x_ = x_next;
    P_ = 0.5 * (P_next + P_next.transpose());
    time_since_update_ += dt;
    if (time_since_update_ > config_.lost_after) {
      track_ = TrackState::Lost;
      return FeatureEkfStatus::Lost;
    }
    return FeatureEkfStatus::Ok;
  }

  /// Fuses a measured feature position z (camera frame) with covariance Sigma_M, after the
  /// Mahalanobis gate NIS = y^T S^-1 y <= gate_nis (Joseph-form covariance update). The first
  /// measurement, the first after Lost, and the one after max_consecutive_rejections gated
  /// ones initialise the track instead.
  FeatureEkfStatus update(const Eigen::Vector3d& z, const Eigen::Matrix3d& Sigma_M) noexcept {
    if (!z.allFinite() || !Sigma_M.allFinite()) return FeatureEkfStatus::RejectedNonFinite;
    if (!isCovariance(Sigma_M)) return FeatureEkfStatus::RejectedInvalid;
    if (track_ != TrackState::Tracking ||
        info_.consecutive_rejections >= config_.max_consecutive_rejections) {
      ++info_.updates_accepted;
      return initialize(z, Sigma_M);
    }
    const Eigen::Vector3d y = z - x_.template head<3>();
    const Eigen::Matrix3d S = P_.template topLeftCorner<3, 3>() + Sigma_M;
    const Eigen::LLT<Eigen::Matrix3d> llt(S);
    if (llt.info() != Eigen::Success) return FeatureEkfStatus::NumericalFailure;
    const double nis = y.dot(llt.solve(y));
    if (!std::isfinite(nis)) return FeatureEkfStatus::NumericalFailure;
    info_.nis = nis;
    if (nis > config_.gate_nis) {
      ++info_.consecutive_rejections;
      ++info_.updates_rejected;
      return FeatureEkfStatus::RejectedOutlier;
    }
    // K = P H^T S^-1 with H = [I 0].
    const Eigen::Matrix<double, kNx, 3> PHt = P_.template leftCols<3>();
    const Eigen::Matrix<double, kNx, 3> K = llt.solve(PHt.transpose()).transpose();
    Eigen::Matrix<double, kNx, kNx> IKH = Eigen::Matrix<double, kNx, kNx>::Identity();
    IKH.template leftCols<3>().noalias() -= K;
    Covariance P_next;
    P_next.noalias() = IKH * P_ * IKH.transpose();
    const Eigen::Matrix<double, kNx, 3> KR = K * Sigma_M;
    P_next.noalias() += KR * K.transpose();
    x_.noalias() += K * y;
    P_ = 0.5 * (P_next + P_next.transpose());
    time_since_update_ = 0.0;
    info_.consecutive_rejections = 0;
    ++info_.updates_accepted;
    return FeatureEkfStatus::Ok;
  }

  TrackState trackState() const noexcept { return track_; }
  bool initialized() const noexcept { return track_ != TrackState::Uninitialized; }
  /// The estimated feature position s in the camera frame (8).
  Eigen::Vector3d position() const noexcept { return x_.template head<3>(); }
  Eigen::Matrix3d positionCovariance() const noexcept { return P_.template topLeftCorner<3, 3>(); }
  const State& state() const noexcept { return x_; }
  const Covariance& covariance() const noexcept { return P_; }
  double timeSinceUpdate() const noexcept { return time_since_update_; }
  const FeatureEkfInfo& info() const noexcept { return info_; }
  const FeatureEkfConfig& config() const noexcept { return config_; }

 private:
  static void require(bool ok, const char* field, const char* rule) {
    if (!ok) throw std::invalid_argument(std::string("FeatureEkfConfig: ") + field + " " + rule);
  }
  static bool isCovariance(const Eigen::Matrix3d& S) noexcept {
    if ((S - S.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + S.cwiseAbs().maxCoeff())) {
      return false;
    }
    return S.diagonal().minCoeff() > 0.0 && Eigen::LLT<Eigen::Matrix3d>(S).info() == Eigen::Success;
  }

  FeatureEkfConfig config_;
  State x_;
  Covariance P_;
  TrackState track_ = TrackState::Uninitialized;
  double time_since_update_ = 0.0;
  FeatureEkfInfo info_;
};

using StaticFeatureEkf = FeatureEkf<FeatureMotionModel::Static>;
using MovingFeatureEkf = FeatureEkf<FeatureMotionModel::ConstantVelocity>;

}  // namespace pnmpc
