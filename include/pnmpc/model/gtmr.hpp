// The generically tilted multirotor (GTMR), paper Sec. II-A, eqs. (1)-(3).
//
// Stored state x = [p q v omega gamma] (13 + n numbers; q = [w x y z] body to world, omega in
// the body frame, gamma the n rotor thrusts); tangent deltas dx = [dp dtheta dv domega dgamma]
// (12 + n) with q <- q ⊗ Exp(dtheta); input u = gamma_dot (2). Dynamics (3) with the body-frame
// kinematics q_dot = 1/2 q ⊗ [0; omega] (see DESIGN.md: the paper prints the world-frame form).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "pnmpc/core/so3.hpp"
#include "pnmpc/model/actuator_limits.hpp"
#include "pnmpc/model/rotor.hpp"

namespace pnmpc {

/// Physical parameters of a GTMR; validated by the Gtmr constructor.
struct GtmrParameters {
  double mass = 0.0;                                  ///< [kg]
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  ///< body inertia J [kg m^2]
  double gravity = 9.81;                              ///< [m/s^2], along -z_W
  std::vector<RotorGeometry> rotors;                  ///< n >= 4 rotors
  ActuatorLimits limits;                              ///< (4a)-(4b)
  bool fully_actuated = false;                        ///< when set, [G_f; G_tau] must have rank 6
};

template <int NumRotors>
class Gtmr {
  static_assert(NumRotors >= 4, "a GTMR has at least 4 rotors");

 public:
  static constexpr int kNumRotors = NumRotors;
  static constexpr int kNx = 13 + NumRotors;
  static constexpr int kNdx = 12 + NumRotors;
  static constexpr int kNu = NumRotors;
  /// The thrusts (the last tangent coordinates) integrate the inputs, gamma+ = gamma + dt u:
  /// their rows of [A B] are [0 I dt I] (core/integrator.hpp).
  static constexpr int kIntegratedInputs = NumRotors;
  // Offsets in the stored state and in the tangent.
  static constexpr int kP = 0, kQ = 3, kV = 7, kW = 10, kG = 13;
  static constexpr int kDp = 0, kDth = 3, kDv = 6, kDw = 9, kDg = 12;

  using State = Eigen::Matrix<double, kNx, 1>;
  using Tangent = Eigen::Matrix<double, kNdx, 1>;
  using Input = Eigen::Matrix<double, kNu, 1>;
  using Thrusts = Eigen::Matrix<double, NumRotors, 1>;
  using Allocation = Eigen::Matrix<double, 3, NumRotors>;
  // Reduced forward sensitivity carried by Rk4 (see sensitivityRate): rows [p q v omega tau],
  // columns [dtheta domega dgamma u] of d x / d [dx u]. The omitted parts are known in closed form
  // along the flow: the dp columns stay [I; 0], the dv columns are [t I; 0; I; 0; 0], and the
  // gamma rows are [0 0 0 0 I t I]; tau is a clock row (every entry equals t, its rate is 1).
  // Row-major: the structured products in sensitivityRate act on contiguous row blocks.
  static constexpr int kSRows = 14, kSCols = 6 + 2 * NumRotors;
  static constexpr int kSPad = (kSCols + 7) / 8 * 8;
  static constexpr int kSth = 0, kSw = 3, kSg = 6, kSu = 6 + NumRotors;  // reduced columns
  static constexpr int kT = 13;                                          // clock row
  using Sensitivity = Eigen::Matrix<double, kSRows, kSPad, Eigen::RowMajor>;
  using RowJacobian = Eigen::Matrix<double, 3, kNdx>;

  /// Invariant: parameters validated; G_f, G_tau, J^-1 and J^-1 G_tau cached from them.
  explicit Gtmr(const GtmrParameters& params) : params_(params) {
    validate();
    G_f_ = pnmpc::allocationForce(params_.rotors);
    G_tau_ = pnmpc::allocationMoment(params_.rotors);
    J_ = params_.inertia;
    J_inv_ = J_.inverse();
    J_inv_G_tau_ = J_inv_ * G_tau_;
    G_f_over_m_ = G_f_ / params_.mass;
    rank_ = pnmpc::allocationRank(G_f_, G_tau_);
    if (params_.fully_actuated && rank_ < 6)
      throw std::invalid_argument("rotors: fully_actuated is set but [G_f; G_tau] has rank " +
                                  std::to_string(rank_) + " < 6");
  }

  const GtmrParameters& parameters() const noexcept { return params_; }
  const Allocation& allocationForce() const noexcept { return G_f_; }
  const Allocation& allocationMoment() const noexcept { return G_tau_; }
  int allocationRank() const noexcept { return rank_; }
  double mass() const noexcept { return params_.mass; }
  const Eigen::Matrix3d& inertia() const noexcept { return J_; }
  double gravity() const noexcept { return params_.gravity; }

  /// A state at rest at position p with attitude q and thrusts gamma.
  static State makeState(const Eigen::Vector3d& p, const Quat& q, const Thrusts& gamma) noexcept {
    State x;
    x << p, q, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), gamma;
    return x;
  }

  /// Linear acceleration (world) and angular acceleration (body) of (3c).
  void accelerations(const State& x, Eigen::Vector3d& a,
                     Eigen::Vector3d& omega_dot) const noexcept {
    const Eigen::Vector3d f = G_f_over_m_ * x.template segment<NumRotors>(kG);
    const Eigen::Vector3d w = x.template segment<3>(kW);
    linearAcceleration(quatToRotation(x.template segment<4>(kQ)), f, a);
    omegaDot(x, w, J_ * w, omega_dot);
  }

  /// Accelerations and their Jacobians in the tangent space (for the output map (6)).
  void accelerations(const State& x, Eigen::Vector3d& a, Eigen::Vector3d& omega_dot,
                     RowJacobian& J_a_dx, RowJacobian& J_omegadot_dx) const noexcept {
    const Eigen::Matrix3d R = quatToRotation(x.template segment<4>(kQ));
    const Eigen::Vector3d w = x.template segment<3>(kW);
    const Eigen::Vector3d Jw = J_ * w;
    const Eigen::Vector3d f = G_f_over_m_ * x.template segment<NumRotors>(kG);
    linearAcceleration(R, f, a);
    omegaDot(x, w, Jw, omega_dot);
    J_a_dx.setZero();
    J_a_dx.template block<3, 3>(0, kDth).noalias() = -R * skew(f);
    J_a_dx.template block<3, NumRotors>(0, kDg).noalias() = R * G_f_over_m_;
    J_omegadot_dx.setZero();
    J_omegadot_dx.template block<3, 3>(0, kDw) = rateJacobian(w, Jw);
    J_omegadot_dx.template block<3, NumRotors>(0, kDg) = J_inv_G_tau_;
  }

  /// xdot = f(x, u) in the embedding, (2)-(3).
  void dynamics(const State& x, const Input& u, State& xdot) const noexcept {
    const Quat q = x.template segment<4>(kQ);
    const Eigen::Vector3d w = x.template segment<3>(kW);
    xdot.template segment<3>(kP) = x.template segment<3>(kV);
    xdot(kQ) = -0.5 * q.template tail<3>().dot(w);
    xdot.template segment<3>(kQ + 1) = 0.5 * (q(0) * w + q.template tail<3>().cross(w));
    Eigen::Vector3d a, wd;
    accelerations(x, a, wd);
    xdot.template segment<3>(kV) = a;
    xdot.template segment<3>(kW) = wd;
    xdot.template segment<NumRotors>(kG) = u;
  }

  /// xdot = f(x, u) and K = dS/dt for the reduced sensitivity S (see Sensitivity): the rows
  /// p, q, v, omega of (df/dx) S_x + (df/du) S_u with the closed-form parts substituted, and 1 for
  /// the clock row. Valid for S of the structure kept by Rk4 (initialSensitivity and linear
  /// combinations of S and K).
  void sensitivityRate(const State& x, const Input& u, const Sensitivity& S, State& xdot,
                       Sensitivity& K) const noexcept {
    Terms t;
    terms(x, t);
    xdot.template segment<3>(kP) = x.template segment<3>(kV);
    const double qw = x(kQ);
    const Eigen::Vector3d qv = x.template segment<3>(kQ + 1);
    const Eigen::Vector3d w = x.template segment<3>(kW);
    xdot(kQ) = -0.5 * qv.dot(w);
    xdot.template segment<3>(kQ + 1) = 0.5 * (qw * w + qv.cross(w));
    xdot.template segment<3>(kV) = t.a;
    xdot.template segment<3>(kW) = t.wd;
    xdot.template segment<NumRotors>(kG) = u;
    const double tau = S(kT, 0);
    // Row operations on whole (padded) rows of S: each K row is a short sum of S rows.
    // p_dot = v
    K.template middleRows<3>(kP) = S.template middleRows<3>(kV);
    // q_dot = 1/2 Omega(w) q + 1/2 Xi(q) w
    const auto& A = t.dq_dq;
    const auto& Bw = t.dq_dw;
    for (int i = 0; i < 4; ++i) {
      K.row(kQ + i) = A(i, (i + 1) & 3) * S.row(kQ + ((i + 1) & 3)) +
                      A(i, (i + 2) & 3) * S.row(kQ + ((i + 2) & 3)) +
                      A(i, (i + 3) & 3) * S.row(kQ + ((i + 3) & 3)) + Bw(i, 0) * S.row(kW) +
                      Bw(i, 1) * S.row(kW + 1) + Bw(i, 2) * S.row(kW + 2);
    }
    // v_dot = R(q) G_f gamma / m - g e_z; d gamma = [0 0 I tau I] in the reduced columns.
    for (int i = 0; i < 3; ++i) {
      K.row(kV + i) = t.dv_dq(i, 0) * S.row(kQ) + t.dv_dq(i, 1) * S.row(kQ + 1) +
                      t.dv_dq(i, 2) * S.row(kQ + 2) + t.dv_dq(i, 3) * S.row(kQ + 3);
      K.template block<1, NumRotors>(kV + i, kSg) += t.RGm.row(i);
      K.template block<1, NumRotors>(kV + i, kSu) += tau * t.RGm.row(i);
    }
    // J omega_dot = G_tau gamma - omega x J omega
    for (int i = 0; i < 3; ++i) {
      K.row(kW + i) =
          t.dw_dw(i, 0) * S.row(kW) + t.dw_dw(i, 1) * S.row(kW + 1) + t.dw_dw(i, 2) * S.row(kW + 2);
      K.template block<1, NumRotors>(kW + i, kSg) += J_inv_G_tau_.row(i);
      K.template block<1, NumRotors>(kW + i, kSu) += tau * J_inv_G_tau_.row(i);
    }
    K.row(kT).setOnes();
  }

  /// Dense Jacobians of the embedding dynamics (reference for tests; the integrator uses
  /// sensitivityRate).
  void dynamicsJacobians(const State& x, const Input&, Eigen::Matrix<double, kNx, kNx>& F_x,
                         Eigen::Matrix<double, kNx, kNu>& F_u) const noexcept {
    Terms t;
    terms(x, t);
    F_x.setZero();
    F_x.template block<3, 3>(kP, kV).setIdentity();
    F_x.template block<4, 4>(kQ, kQ) = t.dq_dq;
    F_x.template block<4, 3>(kQ, kW) = t.dq_dw;
    F_x.template block<3, 4>(kV, kQ) = t.dv_dq;
    F_x.template block<3, NumRotors>(kV, kG) = t.RGm;
    F_x.template block<3, 3>(kW, kW) = t.dw_dw;
    F_x.template block<3, NumRotors>(kW, kG) = J_inv_G_tau_;
    F_u.setZero();
    F_u.template middleRows<NumRotors>(kG).setIdentity();
  }

  /// The reduced sensitivity at the start of an interval: S = [E 0] for E of tangentToEmbedding,
  /// in the reduced layout (tau = 0).
  void initialSensitivity(const State& x, Sensitivity& S) const noexcept {
    S.setZero();
    const double qw = x(kQ);
    const Eigen::Vector3d qv = x.template segment<3>(kQ + 1);
    S.template block<1, 3>(kQ, kSth) = -0.5 * qv.transpose();
    S.template block<3, 3>(kQ + 1, kSth) = 0.5 * (qw * Eigen::Matrix3d::Identity() + skew(qv));
    S.template block<3, 3>(kW, kSw).setIdentity();
  }

  /// d(x ⊞ dx)/d dx at dx = 0.
  void tangentToEmbedding(const State& x, Eigen::Matrix<double, kNx, kNdx>& E) const noexcept {
    E.setZero();
    E.template block<3, 3>(kP, kDp).setIdentity();
    const double qw = x(kQ);
    const Eigen::Vector3d qv = x.template segment<3>(kQ + 1);
    // q ⊗ [1; dtheta/2]
    E.template block<1, 3>(kQ, kDth) = -0.5 * qv.transpose();
    E.template block<3, 3>(kQ + 1, kDth) = 0.5 * (qw * Eigen::Matrix3d::Identity() + skew(qv));
    E.template block<3, 3>(kV, kDv).setIdentity();
    E.template block<3, 3>(kW, kDw).setIdentity();
    E.template block<NumRotors, NumRotors>(kG, kDg).setIdentity();
  }

  /// d(normalize(y) ⊟ normalize(x))/dy at y = x: for the quaternion 2/|q| [-v̂, ŵ I - [v̂]x].
  void embeddingToTangent(const State& x, Eigen::Matrix<double, kNdx, kNx>& P) const noexcept {
    P.setZero();
    P.template block<3, 3>(kDp, kP).setIdentity();
    const Quat q = x.template segment<4>(kQ);
    const double n = q.norm();
    const Quat qh = q / n;
    P.template block<3, 1>(kDth, kQ) = (-2.0 / n) * qh.template tail<3>();
    P.template block<3, 3>(kDth, kQ + 1) =
        (2.0 / n) * (qh(0) * Eigen::Matrix3d::Identity() - skew(qh.template tail<3>()));
    P.template block<3, 3>(kDv, kV).setIdentity();
    P.template block<3, 3>(kDw, kW).setIdentity();
    P.template block<NumRotors, NumRotors>(kDg, kG).setIdentity();
  }

  /// AB = P S for the P of embeddingToTangent, applied block by block to the full sensitivity
  /// that the reduced S stands for (row-major S into a row-major AB: the blocks are row copies).
  template <int Options>
  void projectToTangent(const State& x, const Sensitivity& S,
                        Eigen::Matrix<double, kNdx, kNdx + kNu, Options>& AB) const noexcept {
    constexpr int kR = 3 + 2 * NumRotors;  // reduced columns domega, dgamma, u
    const Quat q = x.template segment<4>(kQ);
    const double n = q.norm();
    const Quat qh = q / n;
    Eigen::Matrix<double, 3, 4> Pq;
    Pq.col(0) = (-2.0 / n) * qh.template tail<3>();
    Pq.template rightCols<3>() =
        (2.0 / n) * (qh(0) * Eigen::Matrix3d::Identity() - skew(qh.template tail<3>()));
    const double tau = S(kT, 0);
    AB.setZero();
    AB.template block<3, 3>(kDp, kDp).setIdentity();
    AB.template block<3, 3>(kDp, kDth) = S.template block<3, 3>(kP, kSth);
    AB.template block<3, 3>(kDp, kDv).diagonal().setConstant(tau);
    AB.template block<3, kR>(kDp, kDw) = S.template block<3, kR>(kP, kSw);
    const Eigen::Matrix<double, 3, kSPad> Sth = Pq * S.template middleRows<4>(kQ);
    AB.template block<3, 3>(kDth, kDth) = Sth.template leftCols<3>();
    AB.template block<3, kR>(kDth, kDw) = Sth.template middleCols<kR>(kSw);
    AB.template block<3, 3>(kDv, kDth) = S.template block<3, 3>(kV, kSth);
    AB.template block<3, 3>(kDv, kDv).setIdentity();
    AB.template block<3, kR>(kDv, kDw) = S.template block<3, kR>(kV, kSw);
    AB.template block<3, kR>(kDw, kDw) = S.template block<3, kR>(kW, kSw);
    AB.template block<NumRotors, NumRotors>(kDg, kDg).setIdentity();
    AB.template block<NumRotors, NumRotors>(kDg, kNdx).diagonal().setConstant(tau);
  }

  /// Projects the quaternion onto the unit sphere; a (near-)zero one has no projection and
  /// becomes NaN, so that callers checking finiteness reject it.
  void normalize(State& x) const noexcept {
    const double n = x.template segment<4>(kQ).norm();
    if (n > 1e-12)
      x.template segment<4>(kQ) /= n;
    else
      x.template segment<4>(kQ).setConstant(std::numeric_limits<double>::quiet_NaN());
  }

  /// x ⊞ dx.
  static void retract(const State& x, const Tangent& dx, State& out) noexcept {
    out = x;
    out.template segment<3>(kP) += dx.template segment<3>(kDp);
    out.template segment<4>(kQ) =
        quatMultiply(x.template segment<4>(kQ), quatExp(dx.template segment<3>(kDth)));
    out.template segment<3>(kV) += dx.template segment<3>(kDv);
    out.template segment<3>(kW) += dx.template segment<3>(kDw);
    out.template segment<NumRotors>(kG) += dx.template segment<NumRotors>(kDg);
  }

  /// x1 ⊟ x0, the tangent delta with x0 ⊞ (x1 ⊟ x0) = x1.
  static void difference(const State& x1, const State& x0, Tangent& dx) noexcept {
    dx.template segment<3>(kDp) = x1.template segment<3>(kP) - x0.template segment<3>(kP);
    dx.template segment<3>(kDth) = quatLog(
        quatMultiply(quatConjugate(x0.template segment<4>(kQ)), x1.template segment<4>(kQ)));
    dx.template segment<3>(kDv) = x1.template segment<3>(kV) - x0.template segment<3>(kV);
    dx.template segment<3>(kDw) = x1.template segment<3>(kW) - x0.template segment<3>(kW);
    dx.template segment<NumRotors>(kDg) =
        x1.template segment<NumRotors>(kG) - x0.template segment<NumRotors>(kG);
  }

  /// Thrusts that hold the vehicle still at attitude q (zero linear and angular acceleration):
  /// the minimum-norm solution of [G_f; G_tau] gamma = [m g R(q)^T e_z; 0]. Returns false when
  /// no such gamma exists (residual above tol), e.g. a tilted hover for a collinear vehicle.
  bool hoverThrusts(const Quat& q, Thrusts& gamma, double tol = 1e-9) const {
    Eigen::Matrix<double, 6, NumRotors> G;
    G << G_f_, G_tau_;
    Eigen::Matrix<double, 6, 1> w;
    w.template head<3>() =
        params_.mass * params_.gravity * quatToRotation(q).transpose() * Eigen::Vector3d::UnitZ();
    w.template tail<3>().setZero();
    gamma = G.completeOrthogonalDecomposition().solve(w);
    return (G * gamma - w).norm() <= tol * (1.0 + w.norm());
  }

 private:
  void validate() const {
    const GtmrParameters& p = params_;
    const int n = static_cast<int>(p.rotors.size());
    if (n < 4)
      throw std::invalid_argument("rotors: " + std::to_string(n) +
                                  " given, a GTMR needs at least 4");
    if (n != NumRotors)
      throw std::invalid_argument("rotors: " + std::to_string(n) +
                                  " given, but the model is compiled for " +
                                  std::to_string(NumRotors));
    if (!(p.mass > 0.0) || !std::isfinite(p.mass))
      throw std::invalid_argument("mass: must be positive and finite, got " +
                                  std::to_string(p.mass));
    if (!p.inertia.allFinite() ||
        (p.inertia - p.inertia.transpose()).norm() > 1e-9 * (1.0 + p.inertia.norm()))
      throw std::invalid_argument("inertia: must be a finite symmetric 3x3 matrix");
    Eigen::LLT<Eigen::Matrix3d> llt(p.inertia);
    if (llt.info() != Eigen::Success || p.inertia.diagonal().minCoeff() <= 0.0)
      throw std::invalid_argument("inertia: must be positive definite");
    if (!(p.gravity >= 0.0) || !std::isfinite(p.gravity))
      throw std::invalid_argument("gravity: must be >= 0 and finite");
    for (int i = 0; i < n; ++i) {
      const RotorGeometry& r = p.rotors[i];
      const std::string f = "rotors[" + std::to_string(i) + "].";
      if (!r.position.allFinite() || !std::isfinite(r.alpha) || !std::isfinite(r.beta) ||
          !std::isfinite(r.drag_to_thrust))
        throw std::invalid_argument(f + "geometry must be finite");
      if (r.spin != 1 && r.spin != -1) throw std::invalid_argument(f + "spin must be +1 or -1");
      if (r.drag_to_thrust < 0.0) throw std::invalid_argument(f + "drag_to_thrust must be >= 0");
    }
    p.limits.validate(n);
  }

  // Terms of f and df/dx at one state, shared by sensitivityRate and dynamicsJacobians.
  struct Terms {
    Eigen::Vector3d a, wd;
    Eigen::Matrix<double, 4, 4> dq_dq;  // 1/2 Omega(w)
    Eigen::Matrix<double, 4, 3> dq_dw;  // 1/2 Xi(q)
    Eigen::Matrix<double, 3, 4> dv_dq;
    Allocation RGm;
    Eigen::Matrix3d dw_dw;
  };

  // Written entry by entry: Eigen's expressions of 3 x 3 temporaries (skew matrices, products
  // with them) compiled to about 1,100 instructions, four times per RK4 step.
  void terms(const State& x, Terms& t) const noexcept {
    const double qw = x(kQ), qx = x(kQ + 1), qy = x(kQ + 2), qz = x(kQ + 3);
    const Thrusts g = x.template segment<NumRotors>(kG);
    const Eigen::Vector3d f = G_f_over_m_ * g;
    const Eigen::Matrix3d R = quatToRotation(x.template segment<4>(kQ));
    const Eigen::Vector3d w = x.template segment<3>(kW);
    const Eigen::Vector3d Jw = J_ * w;
    linearAcceleration(R, f, t.a);
    omegaDot(x, w, Jw, t.wd);
    const double hx = 0.5 * w.x(), hy = 0.5 * w.y(), hz = 0.5 * w.z();
    t.dq_dq << 0.0, -hx, -hy, -hz, hx, 0.0, hz, -hy, hy, -hz, 0.0, hx, hz, hy, -hx, 0.0;
    const double hw = 0.5 * qw, hqx = 0.5 * qx, hqy = 0.5 * qy, hqz = 0.5 * qz;
    t.dq_dw << -hqx, -hqy, -hqz, hw, -hqz, hqy, hqz, hw, -hqx, -hqy, hqx, hw;
    // dv/dq: column 0 = 2 (w f + v x f), columns 1-3 = 2 (v'f I + v f' - f v' - w [f]x)
    const double fx = f.x(), fy = f.y(), fz = f.z();
    const double vf = qx * fx + qy * fy + qz * fz;
    t.dv_dq(0, 0) = 2.0 * (qw * fx + qy * fz - qz * fy);
    t.dv_dq(1, 0) = 2.0 * (qw * fy + qz * fx - qx * fz);
    t.dv_dq(2, 0) = 2.0 * (qw * fz + qx * fy - qy * fx);
    t.dv_dq(0, 1) = 2.0 * vf;
    t.dv_dq(1, 2) = 2.0 * vf;
    t.dv_dq(2, 3) = 2.0 * vf;
    t.dv_dq(0, 2) = 2.0 * (qx * fy - fx * qy + qw * fz);
    t.dv_dq(0, 3) = 2.0 * (qx * fz - fx * qz - qw * fy);
    t.dv_dq(1, 1) = 2.0 * (qy * fx - fy * qx - qw * fz);
    t.dv_dq(1, 3) = 2.0 * (qy * fz - fy * qz + qw * fx);
    t.dv_dq(2, 1) = 2.0 * (qz * fx - fz * qx + qw * fy);
    t.dv_dq(2, 2) = 2.0 * (qz * fy - fz * qy - qw * fx);
    t.RGm.noalias() = R * G_f_over_m_;
    t.dw_dw = rateJacobian(w, Jw);
  }

  // (3c)'s linear acceleration (world): a = R f - g e_z, f = G_f gamma / m (body).
  void linearAcceleration(const Eigen::Matrix3d& R, const Eigen::Vector3d& f,
                          Eigen::Vector3d& a) const noexcept {
    a.noalias() = R * f;
    a.z() -= params_.gravity;
  }

  // omega_dot = J^-1 (G_tau gamma - omega x J omega), with Jw = J omega.
  void omegaDot(const State& x, const Eigen::Vector3d& w, const Eigen::Vector3d& Jw,
                Eigen::Vector3d& omega_dot) const noexcept {
    omega_dot.noalias() = J_inv_G_tau_ * x.template segment<NumRotors>(kG);
    omega_dot.noalias() -= J_inv_ * w.cross(Jw);
  }

  // d omega_dot / d omega = J^-1 ([Jw]x - [w]x J), with Jw = J omega: column j of [w]x J is
  // omega x (column j of J).
  Eigen::Matrix3d rateJacobian(const Eigen::Vector3d& w, const Eigen::Vector3d& Jw) const noexcept {
    Eigen::Matrix3d D;
    for (int j = 0; j < 3; ++j) {
      const double ax = J_(0, j), ay = J_(1, j), az = J_(2, j);
      D(0, j) = w.z() * ay - w.y() * az;
      D(1, j) = w.x() * az - w.z() * ax;
      D(2, j) = w.y() * ax - w.x() * ay;
    }
    D(0, 1) -= Jw.z();
    D(0, 2) += Jw.y();
    D(1, 0) += Jw.z();
    D(1, 2) -= Jw.x();
    D(2, 0) -= Jw.y();
    D(2, 1) += Jw.x();
    Eigen::Matrix3d out;
    out.noalias() = J_inv_ * D;
    return out;
  }

  GtmrParameters params_;
  Allocation G_f_, G_tau_, G_f_over_m_;
  Eigen::Matrix3d J_, J_inv_;
  Allocation J_inv_G_tau_;
  int rank_ = 0;
};

}  // namespace pnmpc
