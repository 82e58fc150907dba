// Ready-made vehicles: a collinear X quadrotor sized like the paper's platform and a fully
// actuated tilted hexarotor.
#pragma once

#include <cmath>

#include "pnmpc/model/gtmr.hpp"

namespace pnmpc::presets {

/// Constant thrust and thrust-rate bounds, the same for every rotor.
inline ActuatorLimits uniformLimits(int n, double gamma_min, double gamma_max, double rate_min,
                                    double rate_max) {
  ActuatorLimits l;
  l.gamma_min.assign(n, gamma_min);
  l.gamma_max.assign(n, gamma_max);
  l.rate_kind = RateBoundKind::Constant;
  l.rate_min.assign(n, rate_min);
  l.rate_max.assign(n, rate_max);
  return l;
}

/// A motor model for a 10-inch propeller on a ~900 kV motor, identified in the manner of
/// Bicego et al. (2020): at hover (about 3.2 N) the thrust can rise by about 20 N/s and fall by
/// about 10 N/s (drag alone slows the propeller).
inline MotorModel typicalMotor() {
  MotorModel m;
  m.thrust_coefficient = 1.2e-5;  // N s^2: 3.2 N at ~516 rad/s
  m.drag_coefficient = 1.9e-7;    // N m s^2
  m.rotor_inertia = 6.0e-5;       // kg m^2 (rotor + propeller)
  m.torque_min = 0.0;             // no active braking: the propeller slows by drag only
  m.torque_max = 0.15;            // N m
  return m;
}

/// Collinear X quadrotor of about 1.3 kg (the paper's platform class): arms of 0.2 m at 45
/// degrees, rotors 0 (front-left) 1 (rear-left) 2 (rear-right) 3 (front-right), alternating
/// spins, thrust in [0.2, 7.5] N and rates in [-40, 40] N/s per rotor.
inline GtmrParameters quadrotorX() {
  GtmrParameters p;
  p.mass = 1.3;
  p.inertia = Eigen::Vector3d(0.015, 0.015, 0.025).asDiagonal();
  p.gravity = 9.81;
  const double d = 0.2 / std::sqrt(2.0);
  const double xs[4] = {d, -d, -d, d};
  const double ys[4] = {d, d, -d, -d};
  const int spins[4] = {1, -1, 1, -1};
  for (int i = 0; i < 4; ++i) {
    RotorGeometry r;
    r.position = Eigen::Vector3d(xs[i], ys[i], 0.0);
    r.spin = spins[i];
    r.drag_to_thrust = 0.016;
    p.rotors.push_back(r);
  }
  p.limits = uniformLimits(4, 0.2, 7.5, -40.0, 40.0);
  return p;
}

/// The same quadrotor with thrust-dependent rate bounds from typicalMotor().
inline GtmrParameters quadrotorXMotorLimited() {
  GtmrParameters p = quadrotorX();
  p.limits.rate_kind = RateBoundKind::Motor;
  p.limits.motors.assign(4, typicalMotor());
  return p;
}

/// Fully actuated hexarotor: arms of 0.3 m every 60 degrees starting at 30 degrees (so that
/// roll is symmetric), each propeller tilted by +-40 degrees about its arm (alternating), with
/// alternating spins, 2.2 kg, thrust in [0.5, 12] N. [G_f; G_tau] has rank 6: it can hover
/// with up to about 23 degrees of roll within its thrust bounds.
inline GtmrParameters tiltedHexarotor() {
  GtmrParameters p;
  p.mass = 2.2;
  p.inertia = Eigen::Vector3d(0.06, 0.06, 0.11).asDiagonal();
  p.gravity = 9.81;
  const double kPi = 3.14159265358979323846;
  for (int i = 0; i < 6; ++i) {
    const double phi = kPi / 6.0 + i * kPi / 3.0;
    RotorGeometry r;
    r.position = Eigen::Vector3d(0.3 * std::cos(phi), 0.3 * std::sin(phi), 0.0);
    r.alpha = (i % 2 == 0 ? 1.0 : -1.0) * 40.0 * kPi / 180.0;
    r.spin = (i % 2 == 0) ? 1 : -1;
    r.drag_to_thrust = 0.016;
    p.rotors.push_back(r);
  }
  p.limits = uniformLimits(6, 0.5, 12.0, -60.0, 60.0);
  p.fully_actuated = true;
  return p;
}

}  // namespace pnmpc::presets
