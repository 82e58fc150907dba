// Rotor geometry of a generically tilted multirotor and the allocation matrices G_f, G_tau
// (paper Sec. II-A, Fig. 1; eq. (3c)).
// The functions are templates with an unused defaulted parameter (`template <int = 0>`) so that
// only a unit that calls one compiles it (allocationRank's QR alone is ~1.5 CPU-s of GCC -O2 in
// every unit that includes the header otherwise).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/QR>
#include <cmath>
#include <vector>

namespace pnmpc {

/// One propeller. Its thrust axis is z_i = R_z(phi_i) R_x(alpha) R_y(beta) e_z, where phi_i is
/// the azimuth of the arm (atan2 of position.y, position.x): alpha tilts the axis about the arm
/// (sideways, tangential to the circle of rotors), beta about the horizontal axis orthogonal to
/// the arm (radially). alpha = beta = 0 is a collinear rotor thrusting along +z_B.
struct RotorGeometry {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< rotor centre in the body frame [m]
  double alpha = 0.0;                                  ///< tilt about the arm [rad]
  double beta = 0.0;                                   ///< tilt about the arm's normal [rad]
  int spin = 1;  ///< +1: spins counter-clockwise about z_i (seen from above), -1: clockwise
  double drag_to_thrust = 0.0;  ///< c_tau / c_f: drag torque per unit thrust [m]
};

/// Unit thrust axis z_i of a rotor in the body frame.
template <int = 0>
Eigen::Vector3d thrustAxis(const RotorGeometry& r) noexcept {
  const double phi =
      (r.position.head<2>().norm() > 1e-12) ? std::atan2(r.position.y(), r.position.x()) : 0.0;
  const double ca = std::cos(r.alpha), sa = std::sin(r.alpha);
  const double cb = std::cos(r.beta), sb = std::sin(r.beta);
  // R_x(alpha) R_y(beta) e_z in the arm frame (x along the arm).
  const Eigen::Vector3d axis_arm(sb, -sa * cb, ca * cb);
  const double cp = std::cos(phi), sp = std::sin(phi);
  return Eigen::Vector3d(cp * axis_arm.x() - sp * axis_arm.y(),
                         sp * axis_arm.x() + cp * axis_arm.y(), axis_arm.z());
}

/// G_f: column i is the body-frame force of rotor i per newton of thrust, z_i.
template <int = 0>
Eigen::Matrix3Xd allocationForce(const std::vector<RotorGeometry>& rotors) {
  Eigen::Matrix3Xd G(3, static_cast<Eigen::Index>(rotors.size()));
  for (std::size_t i = 0; i < rotors.size(); ++i) G.col(i) = thrustAxis(rotors[i]);
  return G;
}

/// G_tau: column i is the body moment of rotor i per newton of thrust: the lever arm
/// p_i x z_i plus the reaction drag torque -spin_i (c_tau/c_f)_i z_i.
template <int = 0>
Eigen::Matrix3Xd allocationMoment(const std::vector<RotorGeometry>& rotors) {
  Eigen::Matrix3Xd G(3, static_cast<Eigen::Index>(rotors.size()));
  for (std::size_t i = 0; i < rotors.size(); ++i) {
    const Eigen::Vector3d z = thrustAxis(rotors[i]);
    G.col(i) = rotors[i].position.cross(z) - rotors[i].spin * rotors[i].drag_to_thrust * z;
  }
  return G;
}

/// Rank of [G_f; G_tau] (4 for a collinear multirotor, 6 for a fully actuated one).
template <int = 0>
int allocationRank(const Eigen::Matrix3Xd& G_f, const Eigen::Matrix3Xd& G_tau) {
  Eigen::MatrixXd G(6, G_f.cols());
  G << G_f, G_tau;
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(G);
  qr.setThreshold(1e-9);
  return static_cast<int>(qr.rank());
}

}  // namespace pnmpc
