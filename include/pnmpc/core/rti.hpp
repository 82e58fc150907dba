// Real-time iteration (RTI) driver: one Gauss-Newton SQP step per sample, split so that only
// the feedback phase lies between the measurement and the command.
//
//   prepare():   shift the plan by one interval (if a feedback happened since), linearise every
//                node, condense (matrix phase, h0, bounds), and with QpStart::Hot solve the QP
//                for the predicted state (dx0 = 0) to factorise H and refresh the working set;
//                with QpStart::Factored only factorise H and the last working set.
//   feedback(x0): dx0 = x0 ⊟ xbar_0, h = h0 + Hx0 dx0, bounds b0 + Cx0 dx0 (by propagating
//                dx0), the QP (factored and hot: vectors only; warm: new matrices from the
//                stored working set; cold: empty working set), softened QP if the hard one is
//                infeasible, expansion, full step.
//
// Riccati shortcut (RtiSettings::riccati_shortcut, on by default): when the last step was a
// Riccati step, or solved the hard QP with at most riccati_max_changes working-set changes, and
// its working set has at most riccati_max_rows bounds and rows, prepare() runs a Riccati
// recursion on the linearised nodes instead of the condensing (Condensing::riccati(): the
// backward products only, no forward sweep, no condensed H, A or QP factorisation), with the
// responses of its step to the multipliers of that working set (Condensing::riccatiWorkingSet():
// one backward and one forward sweep per entry, all entries at once, and their m x m Schur
// complement). feedback() rolls the recursion out from dx0 (du_k = F_k dx_k + f_k), moves the
// step onto the working set, and keeps it when it satisfies the QP's KKT conditions: every other
// bound and row holds and every multiplier has its sign. It may change the working set first, up
// to riccati_max_changes times (drop the most wrong multiplier, or add the most violated row).
// The step kept is the condensed QP's solution (CoreRiccati tests in tests/core/test_core.cpp);
// the QP takes its working set for its next warm start. When the check still fails, feedback()
// condenses and solves the QP from its stored working set (info().riccati_fallback): that step
// costs the recursion and the sweeps on top of the usual one. When H would not be positive
// definite the recursion declines and prepare() condenses as usual (the QP regularises such H),
// and so it does for a working set whose rows are nearly dependent.
//
// Bad input: a non-finite x0, or an x0 off the manifold by more than manifold_tolerance, is
// rejected (InvalidMeasurement); a smaller deviation (float drift of a quaternion) is projected
// and reported in info().measurement_renormalized. Non-finite node parameters make prepare()
// refuse (InvalidParameters) before it shifts. In every rejected case the stored plan is kept
// and the command is the safe input: the previous plan's input for the current sample, clipped
// to the input bounds.
//
// Invariant: after construction nothing allocates; prepare() and feedback() are noexcept.
#pragma once

#include <chrono>
#include <stdexcept>
#include <string>

#include "pnmpc/core/shooting.hpp"

namespace pnmpc {

enum class ShiftStrategy {
  None,            ///< keep the plan where it is (time does not advance, e.g. tests)
  DuplicateLast,   ///< shift by one; last input and last state duplicated
  ResimulateLast,  ///< shift by one; last input duplicated, x_N = Phi(x_N-1, u_N-1)
};

enum class QpStart {
  /// The default. prepare() factorises H and the previous working set without solving;
  /// feedback changes vectors only and makes every working-set change itself. One QP solve per
  /// step where Hot makes two: the shortest step (about 4 % shorter than Hot for the seed and
  /// the quads, docs/control.md), with Hot's feedback when the working set stays and a longer
  /// one when it changes (the changes Hot's predictive solve makes before the measurement).
  Factored,
  Hot,   ///< QP solved for dx0 = 0 in prepare(); feedback only changes vectors
  Warm,  ///< feedback factorises the new H and starts from the previous working set
  Cold,  ///< feedback starts from an empty working set (for comparison)
};

struct RtiSettings : SolverSettings {
  ShiftStrategy shift = ShiftStrategy::ResimulateLast;
  QpStart qp_start = QpStart::Factored;
  /// After a Riccati step, or a step of the hard QP with at most riccati_max_changes working-set
  /// changes, whose working set has at most riccati_max_rows entries, prepare() runs the Riccati
  /// recursion with that working set instead of the condensing, and feedback() keeps the Riccati
  /// step when it satisfies the QP's KKT conditions (it is then the QP's solution), after at most
  /// riccati_max_changes working-set changes; otherwise feedback() condenses and solves the QP from
  /// the stored working set. Off with always_soften (every step then solves the softened QP).
  bool riccati_shortcut = true;
  /// Most working-set entries (bounds and rows) a Riccati step holds, in [0,
  /// Condensing::kRiccatiRows]: 0 keeps it to steps with nothing active (session 23's shortcut).
  /// Its cost grows with the entries (one sweep of the horizon each), the condensed QP's much
  /// less: above some size the QP is the faster path.
  int riccati_max_rows = 32;
  /// Working-set changes a Riccati step may make before the condensed QP takes the step, >= 0.
  int riccati_max_changes = 4;
};

template <class Problem>
class RtiSolver {
 public:
  using Core = detail::Shooting<Problem>;
  using State = typename Core::State;
  using Input = typename Core::Input;
  using Tangent = typename Core::Tangent;
  using Param = typename Core::Param;
  static constexpr int kN = Core::kN, kNu = Core::kNu;

  /// The problem must outlive the solver; it may change its own per-node data between steps.
  explicit RtiSolver(const Problem& problem, const RtiSettings& settings = {})
      : core_(problem, settings),
        shift_(settings.shift),
        start_(settings.qp_start),
        shortcut_(settings.riccati_shortcut && !settings.always_soften),
        riccati_max_rows_(settings.riccati_max_rows),
        riccati_max_changes_(settings.riccati_max_changes) {
    if (riccati_max_rows_ < 0 || riccati_max_rows_ > Core::Cond::kRiccatiRows)
      throw std::invalid_argument("riccati_max_rows: must be in [0, " +
                                  std::to_string(Core::Cond::kRiccatiRows) + "], got " +
                                  std::to_string(riccati_max_rows_));
    if (riccati_max_changes_ < 0)
      throw std::invalid_argument("riccati_max_changes: must be >= 0, got " +
                                  std::to_string(riccati_max_changes_));
  }

  /// Constant-input rollout from x0 as the first plan.
  void initialize(const State& x0, const Input& u) {
    core_.initialize(x0, u);
    shift_pending_ = false;
    prepared_ = false;
    riccati_candidate_ = false;
  }
  void setTrajectory(const std::vector<State>& xs, const std::vector<Input>& us) {
    core_.setTrajectory(xs, us);
    shift_pending_ = false;
    prepared_ = false;
    riccati_candidate_ = false;
  }
  /// Parameters of node k for the horizon that starts at the next measurement.
  void setParameter(int k, const Param& p) { core_.setParameter(k, p); }
  void setShiftStrategy(ShiftStrategy s) noexcept { shift_ = s; }
  void setQpStart(QpStart s) noexcept { start_ = s; }
  void setRiccatiShortcut(bool on) noexcept { shortcut_ = on && !core_.settings().always_soften; }

  /// Preparation phase (before the measurement).
  Status prepare() noexcept {
    const auto t0 = Clock::now();
    info_.prepare_qp_iterations = 0;
    info_.prepare_qp_time_us = 0.0;
    prepared_ = false;
    hot_ready_ = false;
    riccati_ready_ = false;
    info_.prepare_riccati = false;
    info_.riccati_decline = RiccatiDecline::None;
    info_.riccati_rows = 0;
    Status st = Status::Solved;
    if (!core_.parametersFinite()) {
      st = Status::InvalidParameters;
    } else {
      if (shift_pending_ && shift_ != ShiftStrategy::None)
        core_.shift(shift_ == ShiftStrategy::ResimulateLast);
      shift_pending_ = false;
      double cost = 0.0;
      if (!core_.linearize(cost)) {
        st = Status::LinearizationFailed;
      } else if ((info_.riccati_decline = prepareRiccatiStep()) == RiccatiDecline::None) {
        info_.objective = cost;
        info_.max_gap = maxGap();
        prepared_ = true;
        riccati_ready_ = true;
        info_.prepare_riccati = true;
        info_.riccati_rows = core_.riccatiRows();
      } else if (!core_.condense()) {
        st = Status::LinearizationFailed;
      } else {
        info_.objective = cost;
        info_.dropped_rows = core_.condensing().droppedRows();
        info_.max_gap = maxGap();
        prepared_ = true;
        if (start_ == QpStart::Hot) {
          const qp::QpStatus qs = core_.solvePredictive(info_.prepare_qp_iterations);
          info_.prepare_qp_time_us = core_.qp().info().solve_time_us;
          hot_ready_ = qs == qp::QpStatus::Optimal || qs == qp::QpStatus::Infeasible ||
                       qs == qp::QpStatus::IterationLimit;
        } else if (start_ == QpStart::Factored) {
          hot_ready_ = core_.factorPredictive() == qp::QpStatus::Optimal;
          info_.prepare_qp_time_us = core_.qp().info().solve_time_us;
        }
      }
    }
    info_.prepare_status = st;
    info_.status = st;
    info_.prepare_time_us = elapsedUs(t0);
    return st;
  }

  /// Feedback phase: embeds the measured x0, solves, updates the plan, writes the command u0.
  Status feedback(const State& x0, Input& u0) noexcept {
    const auto t0 = Clock::now();
    info_.qp_iterations = 0;
    info_.softened = false;
    info_.slack_total = info_.slack_max = 0.0;
    info_.measurement_renormalized = false;
    info_.riccati_step = false;
    info_.riccati_fallback = false;
    Status st;
    State x0n;
    if (!prepared_) {
      st = info_.prepare_status == Status::Solved ? Status::NotPrepared : info_.prepare_status;
    } else if (!core_.checkMeasurement(x0, x0n, info_.measurement_deviation)) {
      st = Status::InvalidMeasurement;
    } else {
      info_.measurement_renormalized = info_.measurement_deviation > 0.0;
      Tangent dx0;
      core_.model().difference(x0n, core_.states()[0], dx0);
      detail::QpOutcome out;
      int changes = 0;
      info_.riccati_step = riccati_ready_ && core_.solveRiccati(dx0, riccati_max_rows_,
                                                                riccati_max_changes_, changes);
      info_.riccati_changes = changes;
      info_.riccati_fallback = riccati_ready_ && !info_.riccati_step;
      if (info_.riccati_step) {
        out.status = qp::QpStatus::Optimal;
        st = Status::Solved;
      } else if (info_.riccati_fallback && !core_.condense()) {
        st = Status::LinearizationFailed;
      } else {
        // After a Riccati preparation hot_ready_ is false: the QP has no factors for this
        // linearisation and starts from its stored working set (the one the Riccati step held),
        // as Warm does.
        if (info_.riccati_fallback) info_.dropped_rows = core_.condensing().droppedRows();
        const typename Core::Start start = start_ == QpStart::Cold   ? Core::Start::Cold
                                           : start_ == QpStart::Warm ? Core::Start::Warm
                                           : hot_ready_              ? Core::Start::Hot
                                                                     : Core::Start::Warm;
        out = core_.solveQp(dx0, start);
        st = statusOf(out);
      }
      info_.qp_status = out.status;
      info_.qp_iterations = out.iterations;
      info_.softened = out.softened;
      info_.slack_total = out.slack_total;
      info_.slack_max = out.slack_max;
      if (planUpdated(st)) {
        core_.applyStep(1.0);
        core_.mutableStates()[0] = x0n;
      }
      // A Riccati step, or a step of the hard QP (not a softened one) that changed its working
      // set at most riccati_max_changes times: the next preparation's Riccati step holds that
      // working set if it is small enough. After a QP that changed it more, the next one likely
      // does too (the quad's loops at N = 10 have runs of hundreds of such steps, about 35
      // changes each): a Riccati step would fail its check and only add its cost to the QP's.
      riccati_candidate_ =
          st == Status::Solved && (info_.riccati_step || out.iterations <= riccati_max_changes_);
    }
    u0 = planUpdated(st) ? core_.inputs()[0] : safeInput();
    // Time advances by one sample whether or not this step succeeded.
    if (prepared_) shift_pending_ = true;
    prepared_ = false;
    hot_ready_ = false;
    riccati_ready_ = false;
    info_.status = st;
    info_.feedback_time_us = elapsedUs(t0);
    return st;
  }

  const RtiInfo& info() const noexcept { return info_; }
  const std::vector<State>& states() const noexcept { return core_.states(); }
  const std::vector<Input>& inputs() const noexcept { return core_.inputs(); }
  /// The shared machinery (condensed QP, last step, multipliers) for inspection and tests.
  const Core& core() const noexcept { return core_; }

 private:
  using Clock = std::chrono::steady_clock;

  // The Riccati step's preparation when the shortcut is on and the last step qualifies
  // (RiccatiDecline::None), else why not.
  RiccatiDecline prepareRiccatiStep() noexcept {
    if (!shortcut_) return RiccatiDecline::Off;
    if (!riccati_candidate_) return RiccatiDecline::LastStep;
    return core_.prepareRiccati(riccati_max_rows_);
  }

  static constexpr double kCappedIterateTolerance = Core::kCappedIterateTolerance;

  static double elapsedUs(Clock::time_point t0) noexcept {
    return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
  }

  static Status statusOf(const detail::QpOutcome& out) noexcept {
    switch (out.status) {
      case qp::QpStatus::Optimal:
        return out.softened ? Status::SolvedSoftened : Status::Solved;
      case qp::QpStatus::IterationLimit:
        // The dual active-set method is primal feasible only at its end: a capped iterate that
        // violates rows is not applied.
        return out.primal_violation <= kCappedIterateTolerance ? Status::QpIterationLimit
                                                               : Status::QpIterationRejected;
      case qp::QpStatus::Infeasible:
        return Status::QpInfeasible;
      default:
        return Status::QpFailure;
    }
  }

  // The input the previous plan holds for the current sample.
  Input safeInput() const noexcept {
    const int k = (shift_pending_ && shift_ != ShiftStrategy::None && kN > 1) ? 1 : 0;
    Input u = core_.inputs()[k];
    core_.clipInput(0, u);
    return u;
  }

  double maxGap() const noexcept {
    double g = 0.0;
    for (int k = 0; k < kN; ++k) {
      const double v = core_.condensing().node(k).d.template lpNorm<Eigen::Infinity>();
      if (v > g) g = v;
    }
    return g;
  }

  Core core_;
  ShiftStrategy shift_;
  QpStart start_;
  RtiInfo info_;
  bool shortcut_;
  int riccati_max_rows_;
  int riccati_max_changes_;
  bool prepared_ = false;
  bool hot_ready_ = false;
  bool riccati_ready_ = false;      ///< prepare() ran the Riccati recursion, not the condensing
  bool riccati_candidate_ = false;  ///< the last step was a Riccati step or a settled hard QP's
  bool shift_pending_ = false;
};

}  // namespace pnmpc
