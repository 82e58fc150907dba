// Reference trajectories for the simulator: minimum-jerk waypoints (hover-to-hover is two of
// them, a hover is one), circles, and the target of the "track the moving marker" mode.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "pnmpc/core/so3.hpp"
#include "pnmpc/sim/controller_handle.hpp"

namespace pnmpc::sim {

/// Hamilton quaternion [w x y z] of the ZYX Euler angles (roll, pitch, yaw) in radians.
inline Quat quatFromRpy(const Eigen::Vector3d& rpy) noexcept {
  const Eigen::Quaterniond q = Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX());
  return Quat(q.w(), q.x(), q.y(), q.z());
}

/// Body angular velocity of ZYX Euler angles rpy moving at rpy_dot.
inline Eigen::Vector3d bodyRateFromRpy(const Eigen::Vector3d& rpy,
                                       const Eigen::Vector3d& rpy_dot) noexcept {
  const double sr = std::sin(rpy.x()), cr = std::cos(rpy.x());
  const double sp = std::sin(rpy.y()), cp = std::cos(rpy.y());
  return Eigen::Vector3d(rpy_dot.x() - rpy_dot.z() * sp, rpy_dot.y() * cr + rpy_dot.z() * sr * cp,
                         -rpy_dot.y() * sr + rpy_dot.z() * cr * cp);
}

/// Yaw (rad) of a body-to-world quaternion: the heading of the body x axis in the world xy plane.
inline double yawOf(const Quat& q) noexcept {
  const Eigen::Matrix3d R = quatToRotation(q);
  return std::atan2(R(1, 0), R(0, 0));
}

/// A reference trajectory sampled at any time.
class Reference {
 public:
  virtual ~Reference() = default;
  virtual ReferenceSample sample(double t) const = 0;
};

/// Minimum-jerk blend s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 and its first two derivatives in tau:
/// zero velocity and acceleration at both ends.
inline void minimumJerk(double tau, double& s, double& ds, double& dds) noexcept {
  tau = std::clamp(tau, 0.0, 1.0);
  const double t2 = tau * tau, t3 = t2 * tau;
  s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
  ds = 30.0 * t2 * (1.0 - 2.0 * tau + t2);
  dds = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2);
}

struct Waypoint {
  double t = 0.0;                                 ///< arrival time [s]
  Eigen::Vector3d p = Eigen::Vector3d::Zero();    ///< position [m]
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();  ///< roll pitch yaw [rad]
};

/// Rest-to-rest minimum-jerk segments between waypoints (position and Euler angles); holds the
/// first waypoint before its time and the last after its time.
/// Invariant: at least one waypoint, strictly increasing times.
class WaypointReference final : public Reference {
 public:
  explicit WaypointReference(std::vector<Waypoint> w) : w_(std::move(w)) {
    if (w_.empty()) throw std::invalid_argument("reference.waypoints: at least one is needed");
    for (std::size_t i = 1; i < w_.size(); ++i)
      if (!(w_[i].t > w_[i - 1].t))
        throw std::invalid_argument("reference.waypoints[" + std::to_string(i) +
                                    "].t: times must increase strictly");
  }

  ReferenceSample sample(double t) const override {
    ReferenceSample r;
    Eigen::Vector3d rpy = w_.front().rpy, rpy_dot = Eigen::Vector3d::Zero();
    Eigen::Vector3d rpy_dd = Eigen::Vector3d::Zero();
    if (t <= w_.front().t || w_.size() == 1) {
      r.p = w_.front().p;
    } else if (t >= w_.back().t) {
      r.p = w_.back().p;
      rpy = w_.back().rpy;
    } else {
      std::size_t i = 1;
      while (w_[i].t < t) ++i;
      const Waypoint& a = w_[i - 1];
      const Waypoint& b = w_[i];
      const double T = b.t - a.t;
      double s, ds, dds;
      minimumJerk((t - a.t) / T, s, ds, dds);
      r.p = a.p + s * (b.p - a.p);
      r.v = (ds / T) * (b.p - a.p);
      r.a = (dds / (T * T)) * (b.p - a.p);
      rpy = a.rpy + s * (b.rpy - a.rpy);
      rpy_dot = (ds / T) * (b.rpy - a.rpy);
      rpy_dd = (dds / (T * T)) * (b.rpy - a.rpy);
    }
    r.q = quatFromRpy(rpy);
    r.omega = bodyRateFromRpy(rpy, rpy_dot);
    // omega_dot by a central difference of the analytic omega along the Euler path.
    constexpr double h = 1e-5;
    const Eigen::Vector3d rp = rpy + h * rpy_dot, rm = rpy - h * rpy_dot;
    r.omega_dot =
        (bodyRateFromRpy(rp, rpy_dot + h * rpy_dd) - bodyRateFromRpy(rm, rpy_dot - h * rpy_dd)) /
        (2.0 * h);
    return r;
  }

  const std::vector<Waypoint>& waypoints() const noexcept { return w_; }

 private:
  std::vector<Waypoint> w_;
};

/// p(t) = c + r [cos(w t + phase), sin(w t + phase), 0], w = 2 pi / period, constant yaw.
class CircleReference final : public Reference {
 public:
  CircleReference(const Eigen::Vector3d& center, double radius, double period, double phase,
                  double yaw)
      : c_(center),
        r_(radius),
        w_(2.0 * 3.14159265358979323846 / period),
        phase_(phase),
        yaw_(yaw) {
    if (!(radius > 0.0)) throw std::invalid_argument("reference.radius: must be > 0");
    if (!(period > 0.0)) throw std::invalid_argument("reference.period: must be > 0");
  }

  ReferenceSample sample(double t) const override {
    ReferenceSample s;
    const double th = w_ * t + phase_;
    const double c = std::cos(th), sn = std::sin(th);
    s.p = c_ + r_ * Eigen::Vector3d(c, sn, 0.0);
    s.v = r_ * w_ * Eigen::Vector3d(-sn, c, 0.0);
    s.a = -r_ * w_ * w_ * Eigen::Vector3d(c, sn, 0.0);
    s.q = quatFromRpy(Eigen::Vector3d(0.0, 0.0, yaw_));
    return s;
  }

 private:
  Eigen::Vector3d c_;
  double r_, w_, phase_, yaw_;
};

/// "Track the moving marker": hold an offset from the marker's estimated position, predicted
/// forward with its estimated velocity; the yaw is left free (the simulator sets the reference
/// yaw to the current estimated yaw every step, so the attitude residual carries roll and pitch
/// only).
class TrackMarkerReference final : public Reference {
 public:
  explicit TrackMarkerReference(const Eigen::Vector3d& offset) : offset_(offset) {}

  /// The target as estimated at time t0 (world position, velocity) and the yaw to keep.
  void setTarget(double t0, const Eigen::Vector3d& p, const Eigen::Vector3d& v, double yaw) {
    t0_ = t0;
    p_ = p;
    v_ = v;
    yaw_ = yaw;
    has_target_ = true;
  }
  bool hasTarget() const noexcept { return has_target_; }

  ReferenceSample sample(double t) const override {
    ReferenceSample s;
    s.p = p_ + offset_ + (t - t0_) * v_;
    s.v = v_;
    s.q = quatFromRpy(Eigen::Vector3d(0.0, 0.0, yaw_));
    return s;
  }

 private:
  Eigen::Vector3d offset_;
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero(), v_ = Eigen::Vector3d::Zero();
  double t0_ = 0.0, yaw_ = 0.0;
  bool has_target_ = false;
};

}  // namespace pnmpc::sim
