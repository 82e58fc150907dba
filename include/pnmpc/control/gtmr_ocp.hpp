// The paper's OCP (6)-(7) for a generically tilted multirotor with camera-feature pairs, as a
// Problem of the generic core (core/ocp.hpp).
//
// Stage residual (6), weighted by a diagonal W:
//   [p - p_r; Log(q_r^* ⊗ q); v - v_r; omega - omega_r; a - a_r; omega_dot - omega_dot_r;
//    (c_beta_j - 1, c_beta_dot_j) per pair j; u]
// where a and omega_dot follow from the dynamics (3c) (they depend on gamma, a state), and the
// last block is a small input regularisation that keeps the condensed Hessian definite.
// Stage rows: gamma_min <= gamma <= gamma_max (7e); when the rate bounds depend on gamma,
// u - u_max(gamma) <= 0 and u - u_min(gamma) >= 0 (7f) (constant rate bounds are QP simple
// bounds instead); per pair the four FoV rows ±x - tan(a_h) z <= 0, ±y - tan(a_v) z <= 0
// (7g)-(7h) in the smooth multiplied form, softenable. The terminal node has the residual
// without u, the thrust rows and the FoV rows, the latter at the hover attitude for an
// under-actuated vehicle (setTerminalHoverFov).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "pnmpc/core/ocp.hpp"
#include "pnmpc/core/so3.hpp"
#include "pnmpc/model/gtmr.hpp"
#include "pnmpc/perception/camera.hpp"
#include "pnmpc/perception/feature_kinematics.hpp"
#include "pnmpc/perception/fov.hpp"
#include "pnmpc/perception/perception_terms.hpp"

namespace pnmpc {

/// Diagonal weights of the output map (6) and the input regularisation.
struct GtmrWeights {
  Eigen::Vector3d position = Eigen::Vector3d::Constant(30.0);
  Eigen::Vector3d attitude = Eigen::Vector3d::Constant(1.0);
  Eigen::Vector3d velocity = Eigen::Vector3d::Constant(3.0);
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Constant(1.0);
  Eigen::Vector3d acceleration = Eigen::Vector3d::Constant(1e-4);
  Eigen::Vector3d angular_acceleration = Eigen::Vector3d::Constant(1e-4);
  double cos_beta = 1.0;       ///< on c_beta - 1, per pair
  double cos_beta_rate = 0.1;  ///< on c_beta_dot, per pair
  /// On u = gamma_dot. Below ~1e-3 the condensed Hessian's conditioning (min eigenvalue =
  /// this weight) lets consecutive RTI steps jump between bang-bang plans (docs/control.md).
  double input = 1e-3;
  /// W_N = terminal_scale * W (without the input block): a heavy terminal cost makes every
  /// plan end near rest, without which FoV-constrained plans drift (docs/control.md).
  double terminal_scale = 10.0;
};

/// Attitude at which the terminal FoV rows are evaluated.
enum class TerminalFov {
  Auto,           ///< HoverAttitude for allocation rank < 6, Attitude otherwise
  HoverAttitude,  ///< the terminal heading without roll and pitch
  Attitude,       ///< the terminal attitude itself, as at every other node
};

/// One camera-feature pair: which camera sees the feature.
struct PairConfig {
  int camera = 0;
  bool fov_constraint = true;  ///< false: the pair contributes only its cost terms
};

template <int NumRotors, int NumPairs, int Horizon, bool StateDependentRates = false>
class GtmrOcp {
 public:
  using Model = Gtmr<NumRotors>;
  using State = typename Model::State;
  using Input = typename Model::Input;
  static constexpr int kHorizon = Horizon;
  static constexpr int kNumPairs = NumPairs;
  static constexpr int kNdx = Model::kNdx;
  static constexpr int kNu = Model::kNu;
  static constexpr int kNo = 18 + 2 * NumPairs;  ///< output-map residual (6)
  static constexpr int kNr = kNo + NumRotors;    ///< stage: outputs + input regularisation
  static constexpr int kNrN = kNo;
  static constexpr int kNrate = StateDependentRates ? 2 * NumRotors : 0;
  static constexpr int kNc = NumRotors + kNrate + 4 * NumPairs;
  static constexpr int kNcN = NumRotors + 4 * NumPairs;
  // Parameter layout per node: reference p, q, v, omega, a, omega_dot; per pair the world
  // feature position and velocity.
  static constexpr int kPp = 0, kPq = 3, kPv = 7, kPw = 10, kPa = 13, kPwd = 16, kPfeat = 19;
  static constexpr int kNp = 19 + 6 * NumPairs;
  using Param = Eigen::Matrix<double, kNp, 1>;
  template <int R>
  using Vec = Eigen::Matrix<double, R, 1>;
  template <int R, int C>
  using Mat = Eigen::Matrix<double, R, C>;
  template <int R, int C>
  using RowMat = RowMajorMatrix<R, C>;

  /// Invariant: one camera per pair index in range; FoV and extrinsics cached per pair.
  GtmrOcp(const Model& model, double dt, int substeps, const GtmrWeights& weights,
          const std::vector<CameraConfig>& cameras, const std::vector<PairConfig>& pairs)
      : model_(&model), dt_(dt), substeps_(substeps) {
    if (!(dt > 0.0)) throw std::invalid_argument("dt: must be > 0");
    if (substeps < 1) throw std::invalid_argument("substeps: must be >= 1");
    if (static_cast<int>(pairs.size()) != NumPairs)
      throw std::invalid_argument("pairs: " + std::to_string(pairs.size()) +
                                  " given, the controller is compiled for " +
                                  std::to_string(NumPairs));
    if (StateDependentRates != (model.parameters().limits.rate_kind != RateBoundKind::Constant))
      throw std::invalid_argument(
          "limits.rate_kind: constant rate bounds need StateDependentRates = false and "
          "gamma-dependent ones true");
    for (int j = 0; j < NumPairs; ++j) {
      const int c = pairs[j].camera;
      if (c < 0 || c >= static_cast<int>(cameras.size()))
        throw std::invalid_argument("pairs[" + std::to_string(j) +
                                    "].camera: " + std::to_string(c) + " is not one of the " +
                                    std::to_string(cameras.size()) + " cameras");
      const Camera cam(cameras[c]);  // validates the camera configuration
      extrinsics_[j] = cameras[c].extrinsics;
      fov_.push_back(cam.fov());
      fov_enabled_[j] = pairs[j].fov_constraint;
    }
    active_.fill(true);
    terminal_hover_fov_ = model.allocationRank() < 6;
    setWeights(weights);
  }

  void setWeights(const GtmrWeights& w) {
    auto nonneg = [](const auto& v, const char* name) {
      if (!(v.array() >= 0.0).all() || !v.allFinite())
        throw std::invalid_argument(std::string("weights.") + name + ": must be finite and >= 0");
    };
    nonneg(w.position, "position");
    nonneg(w.attitude, "attitude");
    nonneg(w.velocity, "velocity");
    nonneg(w.angular_velocity, "angular_velocity");
    nonneg(w.acceleration, "acceleration");
    nonneg(w.angular_acceleration, "angular_acceleration");
    if (!(w.cos_beta >= 0.0) || !(w.cos_beta_rate >= 0.0))
      throw std::invalid_argument("weights.cos_beta / cos_beta_rate: must be >= 0");
    if (!(w.input > 0.0)) throw std::invalid_argument("weights.input: must be > 0");
    if (!(w.terminal_scale >= 0.0)) throw std::invalid_argument("weights.terminal_scale: >= 0");
    weights_ = w;
    w_stage_.template segment<3>(0) = w.position;
    w_stage_.template segment<3>(3) = w.attitude;
    w_stage_.template segment<3>(6) = w.velocity;
    w_stage_.template segment<3>(9) = w.angular_velocity;
    w_stage_.template segment<3>(12) = w.acceleration;
    w_stage_.template segment<3>(15) = w.angular_acceleration;
    for (int j = 0; j < NumPairs; ++j) {
      w_stage_(18 + 2 * j) = w.cos_beta;
      w_stage_(19 + 2 * j) = w.cos_beta_rate;
    }
    w_stage_.template tail<NumRotors>().setConstant(w.input);
    w_terminal_ = w.terminal_scale * w_stage_.template head<kNo>();
    for (int j = 0; j < NumPairs; ++j) setPairActive(j, active_[j]);
  }
  const GtmrWeights& weights() const noexcept { return weights_; }

  const Model& model() const noexcept { return *model_; }
  double dt() const noexcept { return dt_; }
  int substeps() const noexcept { return substeps_; }
  const CameraExtrinsics& pairExtrinsics(int j) const noexcept { return extrinsics_[j]; }
  const FieldOfView& pairFov(int j) const noexcept { return fov_[j]; }

  /// A pair whose feature is lost contributes neither FoV rows nor perception cost until it is
  /// active again.
  void setPairActive(int j, bool active) noexcept {
    active_[j] = active;
    w_stage_(18 + 2 * j) = active ? weights_.cos_beta : 0.0;
    w_stage_(19 + 2 * j) = active ? weights_.cos_beta_rate : 0.0;
    w_terminal_.template segment<2>(18 + 2 * j) =
        weights_.terminal_scale * w_stage_.template segment<2>(18 + 2 * j);
  }
  bool pairActive(int j) const noexcept { return active_[j]; }

  /// Visibility recovery of pair j: its FoV rows at node k become row <= r (rows in the
  /// multiplied form, metres; r >= 0), a bound the controller shrinks along the horizon so that a
  /// plan from a state far outside the FoV, where the rows of the first nodes cannot hold, brings
  /// the feature into view over time instead of at once
  /// (PerceptiveController::Config::fov_recovery_threshold). 0, the default: the hard rows;
  /// +infinity: no rows.
  void setPairFovRelaxation(int j, int k, double r) noexcept { relax_[j][k] = r > 0.0 ? r : 0.0; }
  double pairFovRelaxation(int j, int k) const noexcept { return relax_[j][k]; }
  /// The pair has FoV rows at all (PairConfig::fov_constraint) and is active.
  bool pairConstrained(int j) const noexcept { return fov_enabled_[j] && active_[j]; }

  /// Terminal FoV rows at the hover attitude (the terminal heading, no roll or pitch) instead of
  /// the terminal attitude. An under-actuated vehicle (allocation rank < 6) can only hover level;
  /// a plan that ends where visibility needs a tilt ends in a state it cannot hold, and the next
  /// plans run away keeping the feature at the edge (docs/control.md). With these rows every
  /// plan ends at a position from which hovering keeps the features in view. Default: on for
  /// rank < 6, off for fully actuated vehicles (they hover at the attitude they have).
  void setTerminalHoverFov(bool on) noexcept { terminal_hover_fov_ = on; }
  bool terminalHoverFov() const noexcept { return terminal_hover_fov_; }

  /// Output-map residual (6) and its Jacobian in the tangent space (no input block), in the first
  /// kNo entries of r and rows of J; J's other rows are set to zero (the stage residual's input
  /// rows: written in place, with no copy of the output block). J: Rows x kNdx, a matrix of
  /// either storage order or the state columns of the row-major [J_r_x J_r_u].
  template <int Rows, class JX>
  void outputResidual(const State& x, const Param& p, Vec<Rows>& r, JX& J) const noexcept {
    static_assert(Rows >= kNo, "outputResidual writes kNo rows");
    static_assert(int(JX::RowsAtCompileTime) == Rows && int(JX::ColsAtCompileTime) == kNdx,
                  "outputResidual: J is Rows x kNdx");
    J.setZero();
    r.template segment<3>(0) = x.template segment<3>(Model::kP) - p.template segment<3>(kPp);
    J.template block<3, 3>(0, Model::kDp).setIdentity();
    const Quat q = x.template segment<4>(Model::kQ);
    const Eigen::Vector3d e = quatLog(quatMultiply(quatConjugate(p.template segment<4>(kPq)), q));
    r.template segment<3>(3) = e;
    J.template block<3, 3>(3, Model::kDth) = rightJacobianInverse(e);
    r.template segment<3>(6) = x.template segment<3>(Model::kV) - p.template segment<3>(kPv);
    J.template block<3, 3>(6, Model::kDv).setIdentity();
    r.template segment<3>(9) = x.template segment<3>(Model::kW) - p.template segment<3>(kPw);
    J.template block<3, 3>(9, Model::kDw).setIdentity();
    Eigen::Vector3d a, wd;
    typename Model::RowJacobian J_a, J_wd;
    model_->accelerations(x, a, wd, J_a, J_wd);
    r.template segment<3>(12) = a - p.template segment<3>(kPa);
    J.template middleRows<3>(12) = J_a;
    r.template segment<3>(15) = wd - p.template segment<3>(kPwd);
    J.template middleRows<3>(15) = J_wd;
    const Eigen::Matrix3d R = quatToRotation(q);
    for (int j = 0; j < NumPairs; ++j) {
      Eigen::Vector3d s, sd;
      FeatureStateJacobian J_s, J_sd;
      featureKinematics(extrinsics_[j], x.template segment<3>(Model::kP), R,
                        x.template segment<3>(Model::kV), x.template segment<3>(Model::kW),
                        p.template segment<3>(kPfeat + 6 * j),
                        p.template segment<3>(kPfeat + 6 * j + 3), s, sd, &J_s, &J_sd);
      double c, cd;
      Eigen::RowVector3d J_c_s, J_cd_s, J_cd_sd;
      cosBeta(s, c, &J_c_s);
      cosBetaRate(s, sd, cd, &J_cd_s, &J_cd_sd);
      r(18 + 2 * j) = c - 1.0;
      r(19 + 2 * j) = cd;
      J.template block<1, 12>(18 + 2 * j, 0).noalias() = J_c_s * J_s;
      J.template block<1, 12>(19 + 2 * j, 0).noalias() = J_cd_s * J_s;
      J.template block<1, 12>(19 + 2 * j, 0).noalias() += J_cd_sd * J_sd;
    }
  }

  void stageResidual(int /*k*/, const State& x, const Input& u, const Param& p, Vec<kNr>& r,
                     Mat<kNr, kNdx>& J_r_x, Mat<kNr, kNu>& J_r_u) const noexcept {
    outputResidual(x, p, r, J_r_x);  // zeros the input rows of J_r_x
    r.template tail<NumRotors>() = u;
    J_r_u.template topRows<kNo>().setZero();
    J_r_u.template bottomRows<NumRotors>().setIdentity();
  }
  void terminalResidual(const State& x, const Param& p, Vec<kNrN>& r,
                        Mat<kNrN, kNdx>& J_r_x) const noexcept {
    outputResidual(x, p, r, J_r_x);
  }
  /// The same with the Jacobians row-major, [J_r_x J_r_u] in one matrix (core/ocp.hpp's optional
  /// form, which the condensing uses).
  void stageResidual(int /*k*/, const State& x, const Input& u, const Param& p, Vec<kNr>& r,
                     RowMat<kNr, kNdx + kNu>& J_r) const noexcept {
    auto J_r_x = J_r.template leftCols<kNdx>();
    outputResidual(x, p, r, J_r_x);
    r.template tail<NumRotors>() = u;
    J_r.template block<kNo, kNu>(0, kNdx).setZero();
    J_r.template block<NumRotors, kNu>(kNo, kNdx).setIdentity();
  }
  void terminalResidual(const State& x, const Param& p, Vec<kNrN>& r,
                        RowMat<kNrN, kNdx>& J_r_x) const noexcept {
    outputResidual(x, p, r, J_r_x);
  }
  /// The residual rows that are unit rows at every point (core/ocp.hpp): the position, velocity
  /// and body-rate errors and the input regularisation (the attitude's rows are Jr^-1(e)).
  void stageUnitRows(int* unit) const noexcept {
    terminalUnitRows(unit);
    for (int i = 0; i < NumRotors; ++i) unit[kNo + i] = kNdx + i;
  }
  void terminalUnitRows(int* unit) const noexcept {
    for (int i = 0; i < kNo; ++i) unit[i] = -1;
    for (int i = 0; i < 3; ++i) {
      unit[i] = Model::kDp + i;
      unit[6 + i] = Model::kDv + i;
      unit[9 + i] = Model::kDw + i;
    }
  }
  void stageWeights(int /*k*/, Vec<kNr>& w) const noexcept { w = w_stage_; }
  void terminalWeights(Vec<kNrN>& w) const noexcept { w = w_terminal_; }

  /// Thrust rows (7e) then FoV rows (7g)-(7h) of x (from fov_offset); J is zeroed first, the
  /// caller's rows between the two included.
  /// With hover_attitude the FoV rows are those of the hover attitude at x's heading.
  template <int Rows>
  void stateRows(const State& x, const Param& p, Vec<Rows>& c, Vec<Rows>& lo, Vec<Rows>& hi,
                 Mat<Rows, kNdx>& J, int fov_offset, bool hover_attitude, int node) const noexcept {
    const auto& l = model_->parameters().limits;
    J.setZero();  // whole (contiguous; row by row the stores are strided), rate rows included
    for (int i = 0; i < NumRotors; ++i) {
      c(i) = x(Model::kG + i);
      lo(i) = l.gamma_min[i];
      hi(i) = l.gamma_max[i];
      J(i, Model::kDg + i) = 1.0;
    }
    Eigen::Matrix3d R = quatToRotation(x.template segment<4>(Model::kQ));
    // Hover attitude: R_z(psi) with psi the heading of R; d psi / d theta for R <- R Exp(theta).
    Eigen::RowVector3d J_psi = Eigen::RowVector3d::Zero();
    if (hover_attitude) {
      const double c0 = R(0, 0), s0 = R(1, 0), n2 = c0 * c0 + s0 * s0;
      if (n2 > 1e-12) {
        const Eigen::RowVector3d J_c0(0.0, -R(0, 2), R(0, 1));  // first column of R [theta]x e1
        const Eigen::RowVector3d J_s0(0.0, -R(1, 2), R(1, 1));
        J_psi = (c0 * J_s0 - s0 * J_c0) / n2;
      }
      const double psi = n2 > 1e-12 ? std::atan2(s0, c0) : 0.0;
      R = Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    }
    constexpr double kInf = std::numeric_limits<double>::infinity();
    for (int j = 0; j < NumPairs; ++j) {
      FeatureStateJacobian J_s;
      const Eigen::Vector3d s = featureInCamera(extrinsics_[j], x.template segment<3>(Model::kP), R,
                                                p.template segment<3>(kPfeat + 6 * j), &J_s);
      if (hover_attitude) {  // the rotation moves about z_W only, by d psi
        const Eigen::Vector3d J_s_psi = J_s.template middleCols<3>(Model::kDth).col(2);
        J_s.template middleCols<3>(Model::kDth).noalias() = J_s_psi * J_psi;
      }
      const int o = fov_offset + 4 * j;
      FieldOfView::Rows rows;
      FieldOfView::RowsJacobian J_rows_s;
      fov_[j].rows(s, rows, &J_rows_s);
      c.template segment<4>(o) = rows;
      J.template block<4, 12>(o, 0).noalias() = J_rows_s * J_s;
      lo.template segment<4>(o).setConstant(-kInf);
      hi.template segment<4>(o).setConstant(
          fov_enabled_[j] && active_[j] ? pairFovRelaxation(j, node) : kInf);
    }
  }

  void stageConstraints(int k, const State& x, const Input& u, const Param& p, Vec<kNc>& c,
                        Vec<kNc>& lo, Vec<kNc>& hi, Mat<kNc, kNdx>& J_c_x,
                        Mat<kNc, kNu>& J_c_u) const noexcept {
    stateRows<kNc>(x, p, c, lo, hi, J_c_x, NumRotors + kNrate, false, k);
    J_c_u.setZero();
    if constexpr (StateDependentRates) {
      constexpr double kInf = std::numeric_limits<double>::infinity();
      const auto& l = model_->parameters().limits;
      for (int i = 0; i < NumRotors; ++i) {
        double rlo, rhi, dlo, dhi;
        l.rateBounds(i, x(Model::kG + i), rlo, rhi, dlo, dhi);
        const int a = NumRotors + i, b = 2 * NumRotors + i;
        c(a) = u(i) - rhi;  // (7f) upper: <= 0
        lo(a) = -kInf;
        hi(a) = 0.0;
        J_c_x(a, Model::kDg + i) = -dhi;  // the row's other entries: zeroed by stateRows
        J_c_u(a, i) = 1.0;
        c(b) = u(i) - rlo;  // (7f) lower: >= 0
        lo(b) = 0.0;
        hi(b) = kInf;
        J_c_x(b, Model::kDg + i) = -dlo;
        J_c_u(b, i) = 1.0;
      }
    }
  }

  void terminalConstraints(const State& x, const Param& p, Vec<kNcN>& c, Vec<kNcN>& lo,
                           Vec<kNcN>& hi, Mat<kNcN, kNdx>& J_c_x) const noexcept {
    stateRows<kNcN>(x, p, c, lo, hi, J_c_x, NumRotors, terminal_hover_fov_, Horizon);
  }

  /// Constant rate bounds (7f) as simple bounds; gamma-dependent ones are rows.
  void inputBounds(int /*k*/, Input& lo, Input& hi) const noexcept {
    const auto& l = model_->parameters().limits;
    constexpr double kInf = std::numeric_limits<double>::infinity();
    for (int i = 0; i < NumRotors; ++i) {
      lo(i) = StateDependentRates ? -kInf : l.rate_min[i];
      hi(i) = StateDependentRates ? kInf : l.rate_max[i];
    }
  }

  /// Only the FoV rows may be relaxed; actuator limits are physical and stay hard.
  bool stageRowSoftenable(int i) const noexcept { return i >= NumRotors + kNrate; }
  bool terminalRowSoftenable(int i) const noexcept { return i >= NumRotors; }

 private:
  const Model* model_;
  double dt_;
  int substeps_;
  GtmrWeights weights_;
  Vec<kNr> w_stage_;
  Vec<kNrN> w_terminal_;
  std::array<CameraExtrinsics, NumPairs> extrinsics_{};
  std::vector<FieldOfView> fov_;  // one per pair, filled at construction
  std::array<bool, NumPairs> fov_enabled_{};
  std::array<bool, NumPairs> active_{};
  std::array<std::array<double, Horizon + 1>, NumPairs> relax_{};
  bool terminal_hover_fov_ = true;
};

}  // namespace pnmpc
