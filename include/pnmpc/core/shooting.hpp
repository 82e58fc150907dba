// Shared machinery of the RTI and SQP drivers: the stored trajectory and parameters, the
// condensed QP with its hard-then-softened solve, input validation, and NLP measures (cost,
// gaps, row violations, L1 merit) used by the SQP globalisation.
//
// Softening (exact penalty): for every softenable row type t (row i of c_k, or row i of c_N)
// two slacks s_lo_t, s_hi_t >= 0, shared by all nodes, relax the scaled (unit-norm) rows to
//   lo~ - s_lo_t <= a~'du <= hi~ + s_hi_t,   with cost  rho (s_lo_t + s_hi_t) + eps/2 |s|^2,
// so a slack is a violation measured in the input space (row violation / row norm), and every
// slack column has coefficient +-1 (slack columns scaled by 1/|row| were ill-conditioned for
// rows of small norm). This is an exact penalty (l1 over row types, l-infinity over nodes):
// when the hard QP is feasible and rho > max_t sum_k |y~_k,t| (scaled duals) the softened QP
// has the hard solution with zero slacks. The reported slack_total / slack_max are the
// linearised row violations of the step in the problem's units.
// Sharing over nodes keeps the fallback QP at N*nu + 2 (nc + ncN) variables, i.e. real-time
// (one slack per node and row would add 2 N nc variables: 640 for the aerial problem).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "pnmpc/core/condensing.hpp"
#include "pnmpc/core/integrator.hpp"
#include "pnmpc/core/ocp.hpp"
#include "pnmpc/core/qp/active_set.hpp"
#include "pnmpc/core/status.hpp"

namespace pnmpc {

/// Settings shared by RtiSolver and SqpSolver.
struct SolverSettings {
  double regularisation = 0.0;         ///< added to the diagonal of every R_k (Levenberg)
  bool soften = true;                  ///< fall back to slacks when the hard QP is infeasible
  bool always_soften = false;          ///< solve the softened QP directly (skips the hard QP)
  double slack_penalty = 1e4;          ///< rho, per unit of row violation (problem units)
  double slack_regularisation = 1e-6;  ///< eps, keeps the softened Hessian positive definite
  /// x0 farther than this from the manifold (|normalize(x0) - x0|_inf) is rejected; closer, it
  /// is projected and the step reports measurement_renormalized.
  double manifold_tolerance = 1e-2;
  qp::QpSettings qp;  ///< of both QPs (hard and softened)

  void validate() const {
    if (!(regularisation >= 0.0) || !std::isfinite(regularisation))
      throw std::invalid_argument("regularisation: must be finite and >= 0");
    if (!(slack_penalty > 0.0) || !std::isfinite(slack_penalty))
      throw std::invalid_argument("slack_penalty: must be finite and > 0");
    if (!(slack_regularisation > 0.0) || !std::isfinite(slack_regularisation))
      throw std::invalid_argument("slack_regularisation: must be finite and > 0");
    if (!(manifold_tolerance >= 0.0))
      throw std::invalid_argument("manifold_tolerance: must be >= 0");
    if (qp.max_iterations < 1) throw std::invalid_argument("qp.max_iterations: must be >= 1");
  }
};

namespace detail {

/// Outcome of a condensed QP solve (hard, then softened if needed).
struct QpOutcome {
  qp::QpStatus status = qp::QpStatus::InvalidInput;
  int iterations = 0;
  bool softened = false;
  double slack_total = 0.0, slack_max = 0.0;
  double primal_violation = 0.0;  ///< largest scaled bound/row violation of the QP's point
};

template <class Problem>
class Shooting {
 public:
  using Dims = OcpDims<Problem>;
  using Model = typename Problem::Model;
  using Cond = Condensing<Problem>;
  static constexpr int kN = Dims::kN, kNdx = Dims::kNdx, kNu = Dims::kNu, kNc = Dims::kNc,
                       kNcN = Dims::kNcN, kNv = Dims::kNv, kNg = Dims::kNg;
  static constexpr int kNs = kNc + kNcN;         ///< softenable row types
  static constexpr int kNvSoft = kNv + 2 * kNs;  ///< variables of the softened QP
  /// A capped QP iterate violating rows by more than this (scaled) is not a usable plan.
  static constexpr double kCappedIterateTolerance = 1e-6;
  using State = typename Dims::State;
  using Input = typename Dims::Input;
  using Tangent = typename Dims::Tangent;
  using Param = typename Dims::Param;
  using VectorX = Eigen::VectorXd;
  // Both QPs use dynamic storage (allocated once in the constructor): one instantiation of the
  // solver serves the hard and the softened QP of every problem in a translation unit, and the
  // QP's big loops gain nothing from fixed sizes at these dimensions.
  using HardQp = qp::ActiveSetQp<Eigen::Dynamic, Eigen::Dynamic>;
  using SoftQp = HardQp;
  static_assert(HardQp::kLower == Cond::kWsLower && HardQp::kUpper == Cond::kWsUpper &&
                    HardQp::kEquality == Cond::kWsEquality,
                "the Riccati step reads the QP's working-set codes");

  Shooting(const Problem& problem, const SolverSettings& s)
      : problem_(&problem),
        rk4_(problem.model(), problem.dt(), problem.substeps()),
        settings_((s.validate(), s)),
        xs_(kN + 1, State::Zero()),
        us_(kN, Input::Zero()),
        ps_(kN + 1, Param::Zero()),
        dx_(kN + 1, Tangent::Zero()),
        lambda_(kN + 1, Tangent::Zero()),
        trial_x_(kN + 1, State::Zero()),
        trial_u_(kN, Input::Zero()),
        qp_(kNv, kNg, s.qp),
        soft_qp_(kNvSoft, kNg, s.qp),
        h_(VectorX::Zero(kNv)),
        lbu_(VectorX::Zero(kNv)),
        ubu_(VectorX::Zero(kNv)),
        lbA_(VectorX::Zero(kNg)),
        ubA_(VectorX::Zero(kNg)),
        du_(VectorX::Zero(kNv)),
        yb_(VectorX::Zero(kNv)),
        yc_(VectorX::Zero(kNg)),
        yc_scaled_(VectorX::Zero(kNg)),
        ws_codes_(Eigen::VectorXi::Zero(kNv + kNg)),
        Hs_(Eigen::MatrixXd::Zero(kNvSoft, kNvSoft)),
        As_(Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>::Zero(kNg,
                                                                                         kNvSoft)),
        hs_(VectorX::Zero(kNvSoft)),
        lbs_(VectorX::Zero(kNvSoft)),
        ubs_(VectorX::Zero(kNvSoft)) {
    // The hard QP reads the condensing's A in place (its rows are unit or zero, and A only
    // changes before the next solve(); a copy of this object rebinds its QP to its own copy of
    // A before a hot start). The softened QP's rows carry slacks: they are copied.
    qp_.settings().reference_unit_rows = true;
  }

  // ---- trajectory and parameters ----------------------------------------------------------
  void setParameter(int k, const Param& p) { ps_.at(static_cast<std::size_t>(k)) = p; }
  const Param& parameter(int k) const { return ps_.at(static_cast<std::size_t>(k)); }
  /// Constant-input rollout from x0 (throws on a non-finite x0 or u: setup-time input).
  void initialize(const State& x0, const Input& u) {
    if (!x0.allFinite() || !u.allFinite())
      throw std::invalid_argument("initialize: x0 and u must be finite");
    xs_[0] = x0;
    model().normalize(xs_[0]);
    for (int k = 0; k < kN; ++k) {
      us_[k] = u;
      rk4_.integrate(xs_[k], us_[k], xs_[k + 1]);
    }
  }
  /// A given trajectory (it may have gaps); sizes N+1 and N.
  void setTrajectory(const std::vector<State>& xs, const std::vector<Input>& us) {
    if (static_cast<int>(xs.size()) != kN + 1 || static_cast<int>(us.size()) != kN)
      throw std::invalid_argument("setTrajectory: need N+1 states and N inputs");
    xs_ = xs;
    us_ = us;
    for (State& x : xs_) model().normalize(x);
  }
  const std::vector<State>& states() const noexcept { return xs_; }
  const std::vector<Input>& inputs() const noexcept { return us_; }
  const Cond& condensing() const noexcept { return cond_; }
  const SolverSettings& settings() const noexcept { return settings_; }
  SolverSettings& settings() noexcept { return settings_; }
  const Model& model() const noexcept { return problem_->model(); }
  const Problem& problem() const noexcept { return *problem_; }
  const Rk4<Model>& integrator() const noexcept { return rk4_; }

  // ---- checks ------------------------------------------------------------------------------
  bool parametersFinite() const noexcept {
    for (const Param& p : ps_)
      if (!p.allFinite()) return false;
    return true;
  }
  /// Validates x0 and projects it onto the manifold into x0n; false if rejected.
  bool checkMeasurement(const State& x0, State& x0n, double& deviation) const noexcept {
    deviation = std::numeric_limits<double>::infinity();
    if (!x0.allFinite()) return false;
    x0n = x0;
    model().normalize(x0n);
    if (!x0n.allFinite()) return false;
    deviation = (x0n - x0).template lpNorm<Eigen::Infinity>();
    return deviation <= settings_.manifold_tolerance;
  }

  // ---- linearisation and QP ----------------------------------------------------------------
  /// Linearise and condense at the stored trajectory; input-bound deltas for the QP.
  bool linearizeAndCondense(double& cost) noexcept { return linearize(cost) && condense(); }

  /// Linearise only (the nodes, input bounds and their deltas for the QP): condense() or
  /// prepareRiccati() follows.
  bool linearize(double& cost) noexcept {
    cost = cond_.linearize(*problem_, rk4_, xs_, us_, ps_, settings_.regularisation);
    if (!std::isfinite(cost)) return false;
    for (int k = 0; k < kN; ++k) {
      lbu_.template segment<kNu>(k * kNu) = cond_.lb.template segment<kNu>(k * kNu) - us_[k];
      ubu_.template segment<kNu>(k * kNu) = cond_.ub.template segment<kNu>(k * kNu) - us_[k];
    }
    // A plan outside its bounds (after a shift or a new bound) is pulled back by the QP.
    for (int j = 0; j < kNv; ++j)
      if (lbu_(j) > ubu_(j)) return false;
    return true;
  }

  /// Condensing of the linearisation (matrix phase and the dx0-independent vectors).
  bool condense() noexcept { return cond_.condense(); }

  /// Riccati recursion instead of the condensing (Condensing::riccati()), with the responses to
  /// the hard QP's last working set (Condensing::riccatiWorkingSet()). Returns
  /// RiccatiDecline::None when prepared, else why not: MaxRows when that set has more than
  /// max_rows entries (checked first: nothing is computed then), Pivot when the condensed H
  /// would not be positive definite or something is not finite, and riccatiWorkingSet()'s
  /// NodeZeroRow or Dependent.
  RiccatiDecline prepareRiccati(int max_rows) noexcept {
    const auto& ws = qp_.workingSet();
    const int active = static_cast<int>((ws.array() != 0).count());
    if (active > std::min(max_rows, Cond::kRiccatiRows)) return RiccatiDecline::MaxRows;
    if (!cond_.riccati()) return RiccatiDecline::Pivot;
    return cond_.riccatiWorkingSet(ws, active);
  }

  /// The Riccati step for dx0 on that working set into du_, dx_, yb_ and yc_, kept when it
  /// satisfies the condensed QP's KKT conditions (Condensing::riccatiSolve(), which may change
  /// the working set up to max_changes times, to at most max_rows entries; changes: how many it
  /// made). The QP then takes
  /// the working set the step ended with, for its next warm start and the next preparation.
  /// False otherwise (du_, dx_ and the multipliers are then the QP's to overwrite).
  /// rowDualsScaled() has no row scaling to apply here (nothing is condensed): after a Riccati
  /// step it is NaN at the active rows and zero elsewhere.
  bool solveRiccati(const Tangent& dx0, int max_rows, int max_changes, int& changes) noexcept {
    if (!cond_.riccatiSolve(dx0, lbu_, ubu_, du_, dx_, yb_, yc_, max_rows, max_changes, changes))
      return false;
    if (changes > 0) {
      cond_.riccatiWorkingSetCodes(ws_codes_);
      qp_.setWorkingSet(ws_codes_);
    }
    yc_scaled_.setZero();
    for (int j = 0; j < cond_.riccatiRows(); ++j)
      if (cond_.riccatiEntry(j) >= kNv)
        yc_scaled_(cond_.riccatiEntry(j) - kNv) = std::numeric_limits<double>::quiet_NaN();
    return true;
  }

  /// Entries of the working set the last Riccati preparation held (0: none).
  int riccatiRows() const noexcept { return cond_.riccatiRows(); }

  /// The hard QP's working set is empty (after its last solve): no bound or row was active.
  bool hardWorkingSetEmpty() const noexcept { return (qp_.workingSet().array() == 0).all(); }

  /// The predictive QP at dx0 = 0 (hot-start preparation: factorises H and refreshes the
  /// working set before the measurement arrives).
  qp::QpStatus solvePredictive(int& iterations) noexcept {
    qp_.declareRows(cond_.row_length.data());  // unit or zero rows, lengths known
    const qp::QpStatus st =
        qp_.solve(cond_.H, cond_.h0, cond_.A, lbu_, ubu_, cond_.lbA0, cond_.ubA0);
    iterations = qp_.info().iterations;
    return st;
  }

  /// The predictive QP's factors only (QpStart::Factored): H and the stored working set
  /// factorised for dx0 = 0, no solve; feedback's hot start solves from them.
  qp::QpStatus factorPredictive() noexcept {
    qp_.declareRows(cond_.row_length.data());
    return qp_.factor(cond_.H, cond_.h0, cond_.A, lbu_, ubu_, cond_.lbA0, cond_.ubA0);
  }

  enum class Start { Hot, Warm, Cold };

  /// Solves the condensed QP for dx0 (hard; softened on infeasibility) into du_, yb_, yc_.
  QpOutcome solveQp(const Tangent& dx0, Start start) noexcept {
    QpOutcome out;
    cond_.embed(dx0, h_, lbA_, ubA_);
    const bool direct = settings_.always_soften && anySoftenable();
    if (!direct) {
      if (start == Start::Cold) qp_.resetWorkingSet();
      if (start == Start::Hot)
        qp_.rebindRows(cond_.A);  // this object may be a copy
      else
        qp_.declareRows(cond_.row_length.data());
      out.status = start == Start::Hot ? qp_.solveHot(h_, lbu_, ubu_, lbA_, ubA_)
                                       : qp_.solve(cond_.H, h_, cond_.A, lbu_, ubu_, lbA_, ubA_);
      out.iterations = qp_.info().iterations;
    }
    // A capped hard QP whose (dual) iterate still violates rows may be infeasible without the
    // proof in reach of the cap: the softened QP is feasible by construction.
    const bool capped_infeasible = out.status == qp::QpStatus::IterationLimit &&
                                   qp_.info().primal_feasibility > kCappedIterateTolerance;
    if (direct || ((out.status == qp::QpStatus::Infeasible || capped_infeasible) &&
                   settings_.soften && anySoftenable())) {
      buildSoftQp();
      if (start == Start::Cold) soft_qp_.resetWorkingSet();
      out.status = soft_qp_.solve(Hs_, hs_, As_, lbs_, ubs_, lbA_, ubA_);
      out.iterations += soft_qp_.info().iterations;
      out.softened = true;
      const auto& z = soft_qp_.primal();
      du_ = z.template head<kNv>();
      yb_ = soft_qp_.dualBounds().template head<kNv>();
      yc_scaled_ = soft_qp_.dualRows();
      out.primal_violation = soft_qp_.info().primal_feasibility;
    } else {
      out.primal_violation = qp_.info().primal_feasibility;
      du_ = qp_.primal();
      yb_ = qp_.dualBounds();
      yc_scaled_ = qp_.dualRows();
    }
    yc_ = yc_scaled_.cwiseProduct(cond_.row_scale);
    cond_.expand(dx0, du_, dx_);
    if (out.softened) linearizedViolation(out.slack_total, out.slack_max);
    return out;
  }

  /// x_k <- x_k ⊞ alpha dx_k, u_k <- u_k + alpha du_k, inputs clipped to their bounds.
  void applyStep(double alpha) noexcept {
    for (int k = 0; k <= kN; ++k) {
      State x;
      const Tangent d = alpha * dx_[k];
      model().retract(xs_[k], d, x);
      xs_[k] = x;
    }
    for (int k = 0; k < kN; ++k) {
      us_[k] += alpha * du_.template segment<kNu>(k * kNu);
      us_[k] = us_[k]
                   .cwiseMax(cond_.lb.template segment<kNu>(k * kNu))
                   .cwiseMin(cond_.ub.template segment<kNu>(k * kNu));
    }
  }

  /// Shift by one interval. resimulate: x_N = Phi(x_N-1, u_N-1) instead of a duplicate.
  void shift(bool resimulate) noexcept {
    for (int k = 0; k < kN; ++k) xs_[k] = xs_[k + 1];
    for (int k = 0; k + 1 < kN; ++k) us_[k] = us_[k + 1];
    if (resimulate) {
      State x;
      rk4_.integrate(xs_[kN - 1], us_[kN - 1], x);
      xs_[kN] = x;
    }
  }

  /// Input bounds of node k clipped onto u (for safe commands).
  void clipInput(int k, Input& u) const noexcept {
    Input lo, hi;
    problem_->inputBounds(k, lo, hi);
    u = u.cwiseMax(lo).cwiseMin(hi);
  }

  // ---- NLP measures (SQP) ------------------------------------------------------------------
  /// Cost, L1 norm of gaps + initial mismatch + row violations, and their infinity norm, at
  /// (xs, us). Rows dropped by the condensing (fixed by x0) are not counted.
  bool evaluate(const std::vector<State>& xs, const std::vector<Input>& us, const State& x0,
                double& cost, double& infeas_l1, double& infeas_inf) const noexcept {
    cost = 0.0;
    infeas_l1 = 0.0;
    infeas_inf = 0.0;
    Tangent g;
    model().difference(x0, xs[0], g);
    accumulate(g.template lpNorm<1>(), g.template lpNorm<Eigen::Infinity>(), infeas_l1, infeas_inf);
    for (int k = 0; k < kN; ++k) {
      State xn;
      rk4_.integrate(xs[k], us[k], xn);
      model().difference(xn, xs[k + 1], g);
      accumulate(g.template lpNorm<1>(), g.template lpNorm<Eigen::Infinity>(), infeas_l1,
                 infeas_inf);
      typename Dims::template Vec<Dims::kNr> r, w;
      typename Dims::template Mat<Dims::kNr, kNdx> Jx;
      typename Dims::template Mat<Dims::kNr, kNu> Ju;
      problem_->stageResidual(k, xs[k], us[k], ps_[k], r, Jx, Ju);
      problem_->stageWeights(k, w);
      cost += 0.5 * r.dot(w.asDiagonal() * r);
      typename Dims::template Vec<kNc> c, lo, hi;
      typename Dims::template Mat<kNc, kNdx> Cx;
      typename Dims::template Mat<kNc, kNu> Cu;
      problem_->stageConstraints(k, xs[k], us[k], ps_[k], c, lo, hi, Cx, Cu);
      for (int i = 0; i < kNc; ++i) {
        if (cond_.row_dropped(k * kNc + i)) continue;
        const double v = violation(c(i), lo(i), hi(i));
        accumulate(v, v, infeas_l1, infeas_inf);
      }
    }
    typename Dims::template Vec<Dims::kNrN> r, w;
    typename Dims::template Mat<Dims::kNrN, kNdx> Jx;
    problem_->terminalResidual(xs[kN], ps_[kN], r, Jx);
    problem_->terminalWeights(w);
    cost += 0.5 * r.dot(w.asDiagonal() * r);
    typename Dims::template Vec<kNcN> c, lo, hi;
    typename Dims::template Mat<kNcN, kNdx> Cx;
    problem_->terminalConstraints(xs[kN], ps_[kN], c, lo, hi, Cx);
    for (int i = 0; i < kNcN; ++i) {
      if (cond_.row_dropped(kN * kNc + i)) continue;
      const double v = violation(c(i), lo(i), hi(i));
      accumulate(v, v, infeas_l1, infeas_inf);
    }
    return std::isfinite(cost) && std::isfinite(infeas_l1);
  }

  /// Gradient of the cost along the last step (dx_, du_): sum q_k'dx_k + r_k'du_k + q_N'dx_N.
  double costDirectionalDerivative() const noexcept {
    double d = cond_.node(kN).q.dot(dx_[kN]);
    for (int k = 0; k < kN; ++k)
      d += cond_.node(k).q.dot(dx_[k]) + cond_.node(k).r.dot(du_.template segment<kNu>(k * kNu));
    return d;
  }

  /// Sum and largest of the linearised row violations at the step, in the problem's units
  /// (nonzero only when softened).
  void linearizedViolation(double& sum, double& largest) const noexcept {
    sum = 0.0;
    largest = 0.0;
    for (int g = 0; g < kNg; ++g) {
      if (cond_.row_dropped(g)) continue;
      const double a = cond_.A.row(g).dot(du_);
      const double v = violation(a, lbA_(g), ubA_(g)) / cond_.row_scale(g);
      sum += v;
      largest = std::max(largest, v);
    }
  }

  // Results of the last QP: step, multipliers (rows in problem units), state deviations.
  const VectorX& du() const noexcept { return du_; }
  const VectorX& boundDuals() const noexcept { return yb_; }
  const VectorX& rowDuals() const noexcept { return yc_; }
  const VectorX& rowDualsScaled() const noexcept { return yc_scaled_; }
  const std::vector<Tangent>& dx() const noexcept { return dx_; }
  const VectorX& gradient() const noexcept { return h_; }
  const VectorX& lbA() const noexcept { return lbA_; }
  const VectorX& ubA() const noexcept { return ubA_; }
  const VectorX& lbu() const noexcept { return lbu_; }
  const VectorX& ubu() const noexcept { return ubu_; }
  const HardQp& qp() const noexcept { return qp_; }
  std::vector<Tangent>& lambda() noexcept { return lambda_; }
  std::vector<State>& trialStates() noexcept { return trial_x_; }
  std::vector<Input>& trialInputs() noexcept { return trial_u_; }
  std::vector<State>& mutableStates() noexcept { return xs_; }
  std::vector<Input>& mutableInputs() noexcept { return us_; }

  static double violation(double v, double lo, double hi) noexcept {
    if (v < lo) return lo - v;
    if (v > hi) return v - hi;
    return 0.0;
  }

 private:
  static void accumulate(double l1, double inf, double& acc_l1, double& acc_inf) noexcept {
    acc_l1 += l1;
    if (inf > acc_inf) acc_inf = inf;
  }

  bool anySoftenable() const noexcept {
    for (int i = 0; i < kNc; ++i)
      if (problem_->stageRowSoftenable(i)) return true;
    for (int i = 0; i < kNcN; ++i)
      if (problem_->terminalRowSoftenable(i)) return true;
    return false;
  }

  void buildSoftQp() noexcept {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    Hs_.topLeftCorner(kNv, kNv) = cond_.H;
    Hs_.bottomRightCorner(2 * kNs, 2 * kNs).diagonal().setConstant(settings_.slack_regularisation);
    As_.leftCols(kNv) = cond_.A;
    As_.rightCols(2 * kNs).setZero();
    hs_.template head<kNv>() = h_;
    hs_.template tail<2 * kNs>().setConstant(settings_.slack_penalty);
    lbs_.template head<kNv>() = lbu_;
    ubs_.template head<kNv>() = ubu_;
    for (int t = 0; t < kNs; ++t) {
      const bool soft =
          t < kNc ? problem_->stageRowSoftenable(t) : problem_->terminalRowSoftenable(t - kNc);
      lbs_(kNv + t) = 0.0;
      lbs_(kNv + kNs + t) = 0.0;
      ubs_(kNv + t) = soft ? kInf : 0.0;
      ubs_(kNv + kNs + t) = soft ? kInf : 0.0;
    }
    for (int g = 0; g < kNg; ++g) {
      if (cond_.row_dropped(g)) continue;
      const int t = g < kN * kNc ? g % (kNc > 0 ? kNc : 1) : kNc + (g - kN * kNc);
      As_(g, kNv + t) = 1.0;
      As_(g, kNv + kNs + t) = -1.0;
    }
  }

  const Problem* problem_;
  Rk4<Model> rk4_;
  SolverSettings settings_;
  std::vector<State> xs_;
  std::vector<Input> us_;
  std::vector<Param> ps_;
  std::vector<Tangent> dx_, lambda_;
  std::vector<State> trial_x_;
  std::vector<Input> trial_u_;
  Cond cond_;
  HardQp qp_;
  SoftQp soft_qp_;
  VectorX h_, lbu_, ubu_, lbA_, ubA_, du_, yb_, yc_, yc_scaled_;
  Eigen::VectorXi ws_codes_;  ///< a Riccati step's working set, for the QP
  Eigen::MatrixXd Hs_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> As_;
  VectorX hs_, lbs_, ubs_;
};

}  // namespace detail
}  // namespace pnmpc
