// The thrusts that hold a vehicle still, for the simulator's initial states and its tests. Its own
// header: the least-squares solve instantiates Eigen's complete orthogonal decomposition, 5 s of
// GCC's front end in every unit that parses it (plant.hpp is parsed by everything that names a
// scenario).
#pragma once

#include <Eigen/Core>
#include <Eigen/QR>
#include <vector>

#include "pnmpc/core/so3.hpp"
#include "pnmpc/model/gtmr.hpp"

namespace pnmpc::sim {

/// Thrusts that hold a vehicle with allocation [G_f; G_tau] (efficiency included) still at
/// attitude q (least squares).
inline Eigen::VectorXd hoverThrusts(const GtmrParameters& p, const std::vector<double>& eta,
                                    const Quat& q) {
  const int n = static_cast<int>(p.rotors.size());
  Eigen::MatrixXd G(6, n);
  G << allocationForce(p.rotors), allocationMoment(p.rotors);
  for (int i = 0; i < n; ++i) G.col(i) *= eta[i];
  Eigen::VectorXd w(6);
  w << p.mass * p.gravity * quatToRotation(q).transpose() * Eigen::Vector3d::UnitZ(),
      Eigen::Vector3d::Zero();
  return G.completeOrthogonalDecomposition().solve(w);
}

}  // namespace pnmpc::sim
