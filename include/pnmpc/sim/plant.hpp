// The true vehicle of the simulation: the GTMR (2)-(3) with its own parameters (model mismatch),
// per-rotor thrust efficiency, saturating actuators and an external wind force, integrated with
// RK4 at a fine step. It checks every command against the true thrust and thrust-rate bounds and
// records by how much the command would have exceeded them before saturating.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "pnmpc/core/so3.hpp"
#include "pnmpc/model/gtmr.hpp"

namespace pnmpc::sim {

/// A 1 - cos gust: force rises from zero to `force` and back over [start, start + duration].
struct Gust {
  double start = 0.0;
  double duration = 1.0;
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  ///< peak world force [N]
};

struct WindConfig {
  Eigen::Vector3d mean_force = Eigen::Vector3d::Zero();  ///< constant world force [N]
  std::vector<Gust> gusts;

  Eigen::Vector3d force(double t) const noexcept {
    Eigen::Vector3d f = mean_force;
    for (const Gust& g : gusts) {
      if (t >= g.start && t <= g.start + g.duration) {
        f += 0.5 * (1.0 - std::cos(2.0 * 3.14159265358979323846 * (t - g.start) / g.duration)) *
             g.force;
      }
    }
    return f;
  }
};

/// Largest amounts by which the commands exceeded the true bounds (0 when never).
struct ActuatorViolation {
  double thrust = 0.0;  ///< [N]: gamma + u dt outside [gamma_min, gamma_max]
  double rate = 0.0;    ///< [N/s]: u outside [u_min(gamma), u_max(gamma)]
  long thrust_steps = 0, rate_steps = 0;
};

/// Invariant: parameters validated (as a Gtmr would), efficiency positive, step > 0.
/// State layout as Gtmr: x = [p q v omega gamma], gamma the commanded actuator thrusts; the
/// force rotor i produces is efficiency_i * gamma_i.
class Plant {
 public:
  Plant(const GtmrParameters& params, std::vector<double> efficiency, double step,
        WindConfig wind = {})
      : params_(params), eta_(std::move(efficiency)), h_(step), wind_(std::move(wind)) {
    n_ = static_cast<int>(params_.rotors.size());
    if (n_ < 4) throw std::invalid_argument("plant.rotors: at least 4 are needed");
    params_.limits.validate(n_);
    if (static_cast<int>(eta_.size()) != n_)
      throw std::invalid_argument("plant.thrust_efficiency: expected " + std::to_string(n_) +
                                  " values, got " + std::to_string(eta_.size()));
    for (double e : eta_)
      if (!(e > 0.0) || !std::isfinite(e))
        throw std::invalid_argument("plant.thrust_efficiency: must be finite and > 0");
    if (!(h_ > 0.0)) throw std::invalid_argument("plant.step: must be > 0");
    if (!(params_.mass > 0.0)) throw std::invalid_argument("plant.mass: must be > 0");
    G_f_ = allocationForce(params_.rotors);
    G_tau_ = allocationMoment(params_.rotors);
    for (int i = 0; i < n_; ++i) {
      G_f_.col(i) *= eta_[i];
      G_tau_.col(i) *= eta_[i];
    }
    J_ = params_.inertia;
    J_inv_ = J_.inverse();
    x_ = Eigen::VectorXd::Zero(13 + n_);
    x_(3) = 1.0;
  }

  int numRotors() const noexcept { return n_; }
  double step() const noexcept { return h_; }
  const GtmrParameters& parameters() const noexcept { return params_; }
  const Eigen::VectorXd& state() const noexcept { return x_; }
  double time() const noexcept { return t_; }
  const ActuatorViolation& violation() const noexcept { return viol_; }

  void reset(const Eigen::VectorXd& x, double t = 0.0) {
    if (x.size() != 13 + n_) throw std::invalid_argument("plant: state of the wrong size");
    x_ = x;
    t_ = t;
  }

  /// Thrust-rate bounds of the true motors at thrust gamma_i.
  void rateBounds(int i, double gamma, double& lo, double& hi) const noexcept {
    double dlo, dhi;
    params_.limits.rateBounds(i, gamma, lo, hi, dlo, dhi);
  }

  /// Holds the command u (thrust rates) for duration T (a multiple of the step, rounded), checking
  /// it against the true bounds and saturating the actuators.
  void advance(const Eigen::VectorXd& u_cmd, double T) {
    const int steps = std::max(1, static_cast<int>(std::lround(T / h_)));
    Eigen::VectorXd u(n_);
    for (int s = 0; s < steps; ++s) {
      for (int i = 0; i < n_; ++i) {
        const double g = x_(13 + i);
        double lo, hi;
        rateBounds(i, g, lo, hi);
        const double ui = std::isfinite(u_cmd(i)) ? u_cmd(i) : 0.0;
        const double rv = std::max({ui - hi, lo - ui, 0.0});
        if (!std::isfinite(u_cmd(i))) viol_.rate = std::numeric_limits<double>::infinity();
        if (rv > 0.0) ++viol_.rate_steps;
        viol_.rate = std::max(viol_.rate, rv);
        const double gn = g + ui * h_;
        const double tv =
            std::max({gn - params_.limits.gamma_max[i], params_.limits.gamma_min[i] - gn, 0.0});
        if (tv > 0.0) ++viol_.thrust_steps;
        viol_.thrust = std::max(viol_.thrust, tv);
        u(i) = std::clamp(ui, lo, hi);
      }
      rk4(u);
      for (int i = 0; i < n_; ++i)
        x_(13 + i) =
            std::clamp(x_(13 + i), params_.limits.gamma_min[i], params_.limits.gamma_max[i]);
      t_ += h_;
    }
  }

  /// xdot of (2)-(3) with the true parameters, efficiency and the wind force at time t.
  void derivative(double t, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                  Eigen::VectorXd& xdot) const {
    const Quat q = x.segment<4>(3);
    const Eigen::Vector3d w = x.segment<3>(10);
    const Eigen::VectorXd g = x.tail(n_);
    xdot.resize(13 + n_);
    xdot.segment<3>(0) = x.segment<3>(7);
    xdot(3) = -0.5 * q.tail<3>().dot(w);
    xdot.segment<3>(4) = 0.5 * (q(0) * w + q.tail<3>().cross(w));
    const Eigen::Vector3d f_body = G_f_ * g;
    xdot.segment<3>(7) = (quatToRotation(q) * f_body + wind_.force(t)) / params_.mass;
    xdot(9) -= params_.gravity;
    xdot.segment<3>(10) = J_inv_ * (G_tau_ * g - w.cross(J_ * w));
    xdot.tail(n_) = u;
  }

 private:
  void rk4(const Eigen::VectorXd& u) {
    Eigen::VectorXd k1, k2, k3, k4;
    derivative(t_, x_, u, k1);
    derivative(t_ + 0.5 * h_, x_ + 0.5 * h_ * k1, u, k2);
    derivative(t_ + 0.5 * h_, x_ + 0.5 * h_ * k2, u, k3);
    derivative(t_ + h_, x_ + h_ * k3, u, k4);
    x_ += (h_ / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    x_.segment<4>(3).normalize();
  }

  GtmrParameters params_;
  std::vector<double> eta_;
  double h_;
  WindConfig wind_;
  int n_ = 0;
  Eigen::Matrix3Xd G_f_, G_tau_;
  Eigen::Matrix3d J_, J_inv_;
  Eigen::VectorXd x_;
  double t_ = 0.0;
  ActuatorViolation viol_;
};

}  // namespace pnmpc::sim
