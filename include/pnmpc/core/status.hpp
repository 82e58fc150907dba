// Statuses and per-step statistics of the RTI and SQP drivers (core/rti.hpp, core/sqp.hpp).
#pragma once

#include "pnmpc/core/qp/qp_types.hpp"

namespace pnmpc {

/// Outcome of RtiSolver::prepare() / feedback(). Only the first three update the stored plan.
enum class Status {
  Solved,               ///< hard QP optimal; plan updated
  SolvedSoftened,       ///< hard QP infeasible, softened QP optimal; info() holds the slack
  QpIterationLimit,     ///< QP stopped at its cap or time budget; its feasible iterate applied
  QpIterationRejected,  ///< QP stopped at its cap with a row-violating iterate; plan kept
  QpInfeasible,         ///< infeasible even with slacks (or nothing softenable); plan kept
  QpFailure,            ///< numerical failure or invalid QP data; plan kept
  InvalidMeasurement,   ///< NaN/Inf in x0, or x0 off the manifold beyond tolerance; plan kept
  InvalidParameters,    ///< NaN/Inf in a node parameter p_k; plan kept (prepare refused)
  LinearizationFailed,  ///< the model or problem produced NaN/Inf at the stored trajectory
  NotPrepared,          ///< feedback() without a successful prepare() since the last feedback
};

/// True when the returned input comes from a new QP solution (the plan was updated).
inline bool planUpdated(Status s) noexcept {
  return s == Status::Solved || s == Status::SolvedSoftened || s == Status::QpIterationLimit;
}

inline const char* toString(Status s) noexcept {
  switch (s) {
    case Status::Solved:
      return "Solved";
    case Status::SolvedSoftened:
      return "SolvedSoftened";
    case Status::QpIterationLimit:
      return "QpIterationLimit";
    case Status::QpIterationRejected:
      return "QpIterationRejected";
    case Status::QpInfeasible:
      return "QpInfeasible";
    case Status::QpFailure:
      return "QpFailure";
    case Status::InvalidMeasurement:
      return "InvalidMeasurement";
    case Status::InvalidParameters:
      return "InvalidParameters";
    case Status::LinearizationFailed:
      return "LinearizationFailed";
    case Status::NotPrepared:
      return "NotPrepared";
  }
  return "Unknown";
}

/// Outcome of SqpSolver::solve().
enum class SqpStatus {
  Converged,            ///< KKT test passed
  MaxIterations,        ///< iteration cap reached; the last accepted iterate is stored
  LineSearchFailed,     ///< no step length met the Armijo condition on the L1 merit
  QpFailure,            ///< a QP failed (infeasible even with slacks, numerical failure, cap)
  InvalidMeasurement,   ///< NaN/Inf in x0 or x0 off the manifold beyond tolerance
  InvalidParameters,    ///< NaN/Inf in a node parameter
  LinearizationFailed,  ///< NaN/Inf from the model or the problem
  TimeBudget,           ///< SqpSettings::time_budget_us spent; the last accepted iterate is stored
};

inline const char* toString(SqpStatus s) noexcept {
  switch (s) {
    case SqpStatus::Converged:
      return "Converged";
    case SqpStatus::MaxIterations:
      return "MaxIterations";
    case SqpStatus::LineSearchFailed:
      return "LineSearchFailed";
    case SqpStatus::QpFailure:
      return "QpFailure";
    case SqpStatus::InvalidMeasurement:
      return "InvalidMeasurement";
    case SqpStatus::InvalidParameters:
      return "InvalidParameters";
    case SqpStatus::LinearizationFailed:
      return "LinearizationFailed";
    case SqpStatus::TimeBudget:
      return "TimeBudget";
  }
  return "Unknown";
}

/// Why prepare() condensed instead of preparing the Riccati step (RtiInfo::riccati_decline).
enum class RiccatiDecline {
  None,      ///< it prepared the Riccati step (RtiInfo::prepare_riccati), or it did not get there
  Off,       ///< RtiSettings::riccati_shortcut is off (or always_soften is on)
  LastStep,  ///< the last step's QP changed its working set more than riccati_max_changes
             ///< times, or the last step failed (or there was none)
  MaxRows,   ///< the working set has more than riccati_max_rows (or kRiccatiRows) entries
  NodeZeroRow,  ///< it holds a row of node 0 that no input reaches (the condensing drops it)
  Dependent,    ///< its entries are nearly dependent (a pivot of M's Cholesky)
  Pivot,        ///< a pivot of the recursion: H not safely positive definite, or not finite
};
constexpr int kNumRiccatiDeclines = 7;  ///< RiccatiDecline's values, None included
static_assert(static_cast<int>(RiccatiDecline::Pivot) == kNumRiccatiDeclines - 1,
              "kNumRiccatiDeclines counts every RiccatiDecline");

inline const char* toString(RiccatiDecline d) noexcept {
  switch (d) {
    case RiccatiDecline::None:
      return "none";
    case RiccatiDecline::Off:
      return "off";
    case RiccatiDecline::LastStep:
      return "last_step";
    case RiccatiDecline::MaxRows:
      return "max_rows";
    case RiccatiDecline::NodeZeroRow:
      return "node_zero_row";
    case RiccatiDecline::Dependent:
      return "dependent";
    case RiccatiDecline::Pivot:
      return "pivot";
  }
  return "unknown";
}

/// Statistics of the last RTI step (prepare() + feedback()).
struct RtiInfo {
  Status status = Status::NotPrepared;  ///< of the last call (prepare or feedback)
  Status prepare_status = Status::NotPrepared;
  qp::QpStatus qp_status = qp::QpStatus::InvalidInput;  ///< of the QP whose step was used
  double prepare_time_us = 0.0;     ///< shift + linearisation + condensing + the QP's part
  double feedback_time_us = 0.0;    ///< embedding + QP + expansion
  int qp_iterations = 0;            ///< working-set changes in feedback (all QPs solved there)
  int prepare_qp_iterations = 0;    ///< of the predictive QP solved in prepare() (Hot; else 0)
  double prepare_qp_time_us = 0.0;  ///< part of prepare_time_us in the QP (Hot, Factored)
  int dropped_rows = 0;             ///< rows with no input dependence (last condensing)
  bool prepare_riccati = false;     ///< prepare() ran the Riccati recursion (riccati_shortcut)
  RiccatiDecline riccati_decline = RiccatiDecline::None;  ///< else why it condensed
  int riccati_rows = 0;           ///< bounds and rows the Riccati preparation held active
  int riccati_changes = 0;        ///< working-set changes of the Riccati step (feedback)
  bool riccati_step = false;      ///< the step is the Riccati step (its KKT checked), no QP
  bool riccati_fallback = false;  ///< it failed its check: feedback() condensed
  bool softened = false;          ///< the softened QP was solved and its step used
  double slack_total = 0.0;       ///< sum of linearised row violations (problem units) if softened
  double slack_max = 0.0;         ///< largest linearised row violation
  bool measurement_renormalized = false;  ///< x0 was projected onto the manifold
  double measurement_deviation = 0.0;     ///< |normalize(x0) - x0|_inf before projection
  double objective = 0.0;                 ///< cost of the linearisation point (before the step)
  double max_gap = 0.0;                   ///< largest shooting gap |Phi(x_k,u_k) ⊟ x_k+1|_inf
};

/// How an RTI step found its step, from its RtiInfo: the classes the benchmarks and pnmpc-sim
/// count and time separately (their costs differ by up to 5x: docs/core.md, "Riccati step").
enum class StepKind {
  Qp,        ///< the condensed QP (no Riccati preparation), or no step at all (see status)
  Riccati,   ///< the Riccati step with nothing active
  Held,      ///< the Riccati step on a working set (held from the last step, or changed in it)
  Fallback,  ///< a Riccati step that failed its KKT check: feedback() condensed and solved the QP
};
constexpr int kNumStepKinds = 4;  ///< StepKind's values
static_assert(static_cast<int>(StepKind::Fallback) == kNumStepKinds - 1,
              "kNumStepKinds counts every StepKind");

inline StepKind stepKind(const RtiInfo& i) noexcept {
  if (i.riccati_step)
    return i.riccati_rows > 0 || i.riccati_changes > 0 ? StepKind::Held : StepKind::Riccati;
  return i.riccati_fallback ? StepKind::Fallback : StepKind::Qp;
}

inline const char* toString(StepKind k) noexcept {
  switch (k) {
    case StepKind::Qp:
      return "qp";
    case StepKind::Riccati:
      return "riccati";
    case StepKind::Held:
      return "held";
    case StepKind::Fallback:
      return "fallback";
  }
  return "unknown";
}

/// Statistics of the last SqpSolver::solve().
struct SqpInfo {
  SqpStatus status = SqpStatus::MaxIterations;
  int iterations = 0;            ///< QPs solved
  int qp_iterations = 0;         ///< sum of working-set changes
  double stationarity = 0.0;     ///< |grad_u L|_inf of the condensed NLP with the QP multipliers
  double feasibility = 0.0;      ///< largest gap, initial-state mismatch or row violation
  double complementarity = 0.0;  ///< largest |multiplier * constraint slack|
  double objective = 0.0;        ///< cost at the returned iterate
  double merit = 0.0;            ///< L1 merit at the returned iterate
  double penalty = 0.0;          ///< L1 penalty weight used
  double last_step = 0.0;        ///< last accepted step length
  bool softened = false;         ///< some QP needed slacks
  double slack_total = 0.0;      ///< of the last QP
  double time_us = 0.0;
};

}  // namespace pnmpc
