// Actuator limits (4a)-(4b), (7e)-(7f): thrust bounds per rotor and thrust-rate bounds that may
// depend on the thrust through a motor model.
#pragma once

#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace pnmpc {

/// Rotor-speed limited motor in the manner of Bicego et al. (2020): thrust gamma = c_f w^2,
/// J_r w_dot = tau_m - c_tau w^2 with tau_m in [torque_min, torque_max]. Then
/// gamma_dot = (2 sqrt(c_f gamma) / J_r) (tau_m - (c_tau / c_f) gamma), so the rate bounds are
/// that expression at torque_min and torque_max.
struct MotorModel {
  double thrust_coefficient = 0.0;  ///< c_f [N s^2]
  double drag_coefficient = 0.0;    ///< c_tau [N m s^2]
  double rotor_inertia = 0.0;       ///< J_r [kg m^2]
  double torque_min = 0.0;          ///< [N m]
  double torque_max = 0.0;          ///< [N m]
};

enum class RateBoundKind { Constant, Motor, Custom };

/// Bounds on gamma and on u = gamma_dot for every rotor. Invariant after validate():
/// gamma_min < gamma_max element-wise; with Constant rates rate_min < rate_max.
struct ActuatorLimits {
  std::vector<double> gamma_min, gamma_max;  ///< [N]
  RateBoundKind rate_kind = RateBoundKind::Constant;
  std::vector<double> rate_min, rate_max;  ///< [N/s], Constant kind
  std::vector<MotorModel> motors;          ///< Motor kind
  /// Custom kind: rate bounds and their derivatives for rotor i at thrust gamma.
  std::function<void(int i, double gamma, double& lo, double& hi, double& dlo, double& dhi)> custom;

  /// Rate bounds lo <= u_i <= hi at thrust gamma and their derivatives in gamma.
  void rateBounds(int i, double gamma, double& lo, double& hi, double& dlo,
                  double& dhi) const noexcept {
    switch (rate_kind) {
      case RateBoundKind::Constant:
        lo = rate_min[i];
        hi = rate_max[i];
        dlo = dhi = 0.0;
        return;
      case RateBoundKind::Motor: {
        const MotorModel& m = motors[i];
        const double g = gamma > 1e-9 ? gamma : 1e-9;
        const double k = m.drag_coefficient / m.thrust_coefficient;
        const double a = 2.0 * std::sqrt(m.thrust_coefficient) / m.rotor_inertia;
        const double sg = std::sqrt(g), half_inv_sg = 0.5 / sg;
        lo = a * sg * (m.torque_min - k * g);
        hi = a * sg * (m.torque_max - k * g);
        dlo = a * ((m.torque_min - k * g) * half_inv_sg - k * sg);
        dhi = a * ((m.torque_max - k * g) * half_inv_sg - k * sg);
        return;
      }
      case RateBoundKind::Custom:
        custom(i, gamma, lo, hi, dlo, dhi);
        return;
    }
  }

  /// Throws std::invalid_argument naming the field when the limits are unusable for n rotors.
  void validate(int n) const {
    auto need = [n](const std::vector<double>& v, const char* name) {
      if (static_cast<int>(v.size()) != n)
        throw std::invalid_argument(std::string("limits.") + name + ": expected " +
                                    std::to_string(n) + " values, got " + std::to_string(v.size()));
      for (std::size_t i = 0; i < v.size(); ++i)
        if (!std::isfinite(v[i]))
          throw std::invalid_argument(std::string("limits.") + name + "[" + std::to_string(i) +
                                      "] must be finite");
    };
    need(gamma_min, "gamma_min");
    need(gamma_max, "gamma_max");
    for (int i = 0; i < n; ++i) {
      if (gamma_min[i] < 0.0)
        throw std::invalid_argument("limits.gamma_min[" + std::to_string(i) +
                                    "] must be >= 0 (propellers only push), got " +
                                    std::to_string(gamma_min[i]));
      if (!(gamma_min[i] < gamma_max[i]))
        throw std::invalid_argument(
            "limits.gamma_min[" + std::to_string(i) + "] = " + std::to_string(gamma_min[i]) +
            " must be < gamma_max[" + std::to_string(i) + "] = " + std::to_string(gamma_max[i]));
    }
    if (rate_kind == RateBoundKind::Constant) {
      need(rate_min, "rate_min");
      need(rate_max, "rate_max");
      for (int i = 0; i < n; ++i)
        if (!(rate_min[i] < rate_max[i]))
          throw std::invalid_argument("limits.rate_min[" + std::to_string(i) +
                                      "] must be < rate_max[" + std::to_string(i) + "]");
    } else if (rate_kind == RateBoundKind::Motor) {
      if (static_cast<int>(motors.size()) != n)
        throw std::invalid_argument("limits.motors: expected " + std::to_string(n) +
                                    " motor models, got " + std::to_string(motors.size()));
      for (int i = 0; i < n; ++i) {
        const MotorModel& m = motors[i];
        const std::string f = "limits.motors[" + std::to_string(i) + "].";
        if (!(m.thrust_coefficient > 0.0))
          throw std::invalid_argument(f + "thrust_coefficient must be > 0");
        if (!(m.drag_coefficient >= 0.0))
          throw std::invalid_argument(f + "drag_coefficient must be >= 0");
        if (!(m.rotor_inertia > 0.0)) throw std::invalid_argument(f + "rotor_inertia must be > 0");
        if (!(m.torque_min < m.torque_max))
          throw std::invalid_argument(f + "torque_min must be < torque_max");
      }
    } else if (!custom) {
      throw std::invalid_argument("limits.custom: rate_kind is Custom but no function is set");
    }
  }
};

}  // namespace pnmpc
