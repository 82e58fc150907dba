// A non-perceptive baseline behind the same ControllerHandle: a geometric position/attitude
// controller (Lee et al. style PD on SE(3)) with allocation by pseudo-inverse and a first-order
// thrust-rate loop. It ignores the cameras: it is what pnmpc-sim runs with `controller.type:
// baseline`, to compare against the NMPC and to exercise the simulator without it.
#pragma once

#include <Eigen/Core>
#include <Eigen/QR>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "pnmpc/model/gtmr.hpp"
#include "pnmpc/sim/controller_handle.hpp"

namespace pnmpc::sim {

/// Invariant: the model parameters are valid; pinv_ maps the wrench the vehicle can produce
/// (4 rows [f_z; tau] for collinear vehicles, 6 for fully actuated ones) to thrusts.
class BaselineController final : public ControllerHandle {
 public:
  BaselineController(const GtmrParameters& params, int num_pairs, int horizon, double dt)
      : p_(params), pairs_(num_pairs), horizon_(horizon), dt_(dt), refs_(horizon + 1) {
    n_ = static_cast<int>(p_.rotors.size());
    p_.limits.validate(n_);
    G_f_ = allocationForce(p_.rotors);
    G_tau_ = allocationMoment(p_.rotors);
    full_ = allocationRank(G_f_, G_tau_) == 6;
    Eigen::MatrixXd G(full_ ? 6 : 4, n_);
    if (full_)
      G << G_f_, G_tau_;
    else
      G << G_f_.row(2), G_tau_;
    pinv_ = G.completeOrthogonalDecomposition().pseudoInverse();
    u_ = Eigen::VectorXd::Zero(n_);
  }

  int numRotors() const noexcept override { return n_; }
  int numPairs() const noexcept override { return pairs_; }
  int horizon() const noexcept override { return horizon_; }
  double dt() const noexcept override { return dt_; }
  const char* name() const noexcept override { return "baseline-geometric"; }

  void reset(const Eigen::VectorXd&) override { u_.setZero(); }
  void setReference(int k, const ReferenceSample& r) override {
    if (k >= 0 && k <= horizon_) refs_[k] = r;
  }
  void setFeatureWorld(int, const Eigen::Vector3d&, const Eigen::Vector3d&) override {}
  void setFeatureFromCamera(int, const Eigen::Vector3d&, const Eigen::VectorXd&,
                            const Eigen::Vector3d&) override {}
  void setPairActive(int, bool) override {}

  StepReport step(const Eigen::VectorXd& x) override {
    const auto t0 = std::chrono::steady_clock::now();
    const ReferenceSample& r = refs_[0];
    const Eigen::Vector3d p = x.segment<3>(0), v = x.segment<3>(7), w = x.segment<3>(10);
    const Eigen::Matrix3d R = quatToRotation(x.segment<4>(3).normalized());
    const Eigen::VectorXd gamma = x.tail(n_);
    const Eigen::Vector3d a_des =
        r.a + kp_ * (r.p - p) + kd_ * (r.v - v) + Eigen::Vector3d(0.0, 0.0, p_.gravity);
    Eigen::Matrix3d R_des = quatToRotation(r.q);
    if (!full_) {  // thrust axis along a_des, heading of the reference
      const Eigen::Vector3d b3 = a_des.normalized();
      const Eigen::Vector3d c1 = R_des.col(0);
      Eigen::Vector3d b2 = b3.cross(c1);
      if (b2.norm() < 1e-6) b2 = R.col(1);
      b2.normalize();
      R_des.col(0) = b2.cross(b3);
      R_des.col(1) = b2;
      R_des.col(2) = b3;
    }
    const Eigen::Matrix3d E = R_des.transpose() * R - R.transpose() * R_des;
    const Eigen::Vector3d e_R(0.5 * E(2, 1), 0.5 * E(0, 2), 0.5 * E(1, 0));
    const Eigen::Vector3d tau =
        p_.inertia * (-kr_ * e_R - kw_ * (w - R.transpose() * R_des * r.omega)) +
        w.cross(p_.inertia * w);
    Eigen::VectorXd wrench(full_ ? 6 : 4);
    if (full_)
      wrench << p_.mass * R.transpose() * a_des, tau;
    else
      wrench << p_.mass * a_des.dot(R.col(2)), tau;
    Eigen::VectorXd g_des = pinv_ * wrench;
    for (int i = 0; i < n_; ++i) {
      g_des(i) = std::clamp(g_des(i), p_.limits.gamma_min[i], p_.limits.gamma_max[i]);
      double lo, hi, dlo, dhi;
      p_.limits.rateBounds(i, gamma(i), lo, hi, dlo, dhi);
      u_(i) = std::clamp((g_des(i) - gamma(i)) / tau_motor_, lo, hi);
      if (!std::isfinite(u_(i))) u_(i) = 0.0;
    }
    StepReport rep;
    rep.status = "Baseline";
    rep.solve_time_us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    rep.feedback_time_us = rep.solve_time_us;
    return rep;
  }

  Eigen::VectorXd command() const override { return u_; }

 private:
  GtmrParameters p_;
  int pairs_, horizon_;
  double dt_;
  std::vector<ReferenceSample> refs_;
  int n_ = 0;
  bool full_ = false;
  Eigen::Matrix3Xd G_f_, G_tau_;
  Eigen::MatrixXd pinv_;
  Eigen::VectorXd u_;
  double kp_ = 6.0, kd_ = 4.5, kr_ = 60.0, kw_ = 12.0, tau_motor_ = 0.02;
};

}  // namespace pnmpc::sim
