// Status, settings and statistics shared by pnmpc's QP solver and its tools.
#pragma once

namespace pnmpc::qp {

/// Outcome of a QP solve. Only `Optimal` means that the returned point is a KKT point.
enum class QpStatus {
  Optimal,           ///< KKT conditions hold to the tolerances in QpSettings
  Infeasible,        ///< proven by a dual certificate (a violated row that no combination fixes)
  IterationLimit,    ///< iteration cap or time budget hit; the point is the last (dual) iterate
  NumericalFailure,  ///< H not positive semidefinite, a breakdown, or a certificate that failed
  InvalidInput       ///< NaN/Inf in the data, lb > ub, lbA > ubA, wrong sizes, no factorisation
};

inline const char* toString(QpStatus status) noexcept {
  switch (status) {
    case QpStatus::Optimal:
      return "Optimal";
    case QpStatus::Infeasible:
      return "Infeasible";
    case QpStatus::IterationLimit:
      return "IterationLimit";
    case QpStatus::NumericalFailure:
      return "NumericalFailure";
    case QpStatus::InvalidInput:
      return "InvalidInput";
  }
  return "Unknown";
}

/// A general row whose Euclidean norm is at most this is a zero row: it is never active, and
/// 0 in [lbA, ubA] (to the feasibility tolerance) is checked instead, or the QP is Infeasible.
/// Absolute on purpose: every other row is scaled by its own norm, so whether a row is zero
/// cannot depend on the other rows (a test relative to the largest row norm let a row of norm
/// 1e154 turn ordinary rows into "zero rows" and lose a contradiction; fuzz finding 5).
inline constexpr double kZeroRowNorm = 1e-14;

/// QpSettings::reference_unit_rows: a row counts as unit when its squared norm is within this of
/// 1 (a row scaled by 1 / |a| in double, as the condensing scales its rows, is within about
/// n eps of 1).
inline constexpr double kUnitRowTol = 4e-12;

/// Solver settings. Tolerances are relative: a violation of constraint i counts when it exceeds
/// `feasibility_tol * max(1, |bound_i|)`, rows being scaled to unit Euclidean norm first.
struct QpSettings {
  int max_iterations = 1000;          ///< active-set changes (adds + drops) per solve
  double time_budget_us = 0.0;        ///< <= 0: no budget; checked every few iterations
  double psd_regularisation = 1e-7;   ///< proximal weight, relative to max(1, max diag H)
  double feasibility_tol = 1e-9;      ///< primal feasibility (scaled rows, relative to bound)
  double optimality_tol = 1e-6;       ///< gate on the (relative) KKT residuals for Optimal
  double dependency_tol = 1e-10;      ///< |projected normal| / |normal| below this: dependent
  double proximal_tol = 1e-11;        ///< stop proximal iterations at this relative step
  int max_proximal_iterations = 200;  ///< outer proximal-point iterations for singular H
  /// A warm or hot start that ends in NumericalFailure is solved again from the empty working
  /// set, within the same iteration cap and time budget (QpInfo::retried_cold).
  bool retry_cold = true;
  /// When set, a row-major A with direct access whose rows all have unit Euclidean norm (|a|^2
  /// within kUnitRowTol of 1) or are exactly zero is read in place instead of being copied and
  /// scaled (QpInfo::rows_referenced; never for m = 0): it must then stay alive and unchanged until
  /// the next solve(), since solveHot() and the outputs read it too. Any other A is copied as
  /// without the setting.
  /// The hard QP of core/shooting.hpp sets it: the condensing's rows are unit or zero.
  bool reference_unit_rows = false;
};

/// Statistics of the last solve. Residuals are computed on the scaled problem (rows of unit
/// norm) and divided by max(1, the largest term of the equation they belong to).
struct QpInfo {
  QpStatus status = QpStatus::InvalidInput;
  int iterations = 0;               ///< working-set changes (adds + drops), all proximal rounds
  int working_set_size = 0;         ///< active bounds + active rows at return
  int proximal_iterations = 0;      ///< outer rounds (1 when H is positive definite)
  double regularisation = 0.0;      ///< proximal weight used (0 when H is positive definite)
  double stationarity = 0.0;        ///< |H z + h - yb - A' yc|_inf, relative
  double primal_feasibility = 0.0;  ///< largest bound/row violation (scaled rows)
  double dual_feasibility = 0.0;    ///< largest multiplier of the wrong sign (scaled rows)
  double complementarity = 0.0;     ///< largest |multiplier * slack| (scaled rows)
  double solve_time_us = 0.0;
  double objective = 0.0;             ///< 1/2 z'Hz + h'z with the original H
  bool warm_started = false;          ///< started from a stored working set
  bool factorisation_reused = false;  ///< hot start: Cholesky and working-set QR kept
  bool retried_cold = false;          ///< the warm/hot start failed; solved again cold
  bool rows_referenced = false;       ///< A read in place (QpSettings::reference_unit_rows)

  double maxResidual() const noexcept {
    double r = stationarity;
    if (primal_feasibility > r) r = primal_feasibility;
    if (dual_feasibility > r) r = dual_feasibility;
    if (complementarity > r) r = complementarity;
    return r;
  }
};

}  // namespace pnmpc::qp
