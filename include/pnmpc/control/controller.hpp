// The perception- and motor-constrained GTMR controller: the class a flight stack includes and
// calls at 500 Hz-1 kHz. It assembles the paper's OCP (6)-(7) (control/gtmr_ocp.hpp) and runs
// it with the RTI driver of the core (prepare() before the measurement, feedback(x) after it).
//
//   PerceptiveController<4, 2, 20> ctrl(config);        // validated, all memory allocated here
//   ctrl.reset(x);                                      // first plan: hover thrusts at x
//   loop: ctrl.setReference(k, ref_k) for k = 0..N;     // from the planner
//         ctrl.setFeatureFromCamera(j, s_j, x);         // from the feature EKF
//         ctrl.prepare();  x = measure();  ctrl.feedback(x);  send(ctrl.command());
#pragma once

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "pnmpc/control/gtmr_ocp.hpp"
#include "pnmpc/core/rti.hpp"
#include "pnmpc/model/gtmr.hpp"

namespace pnmpc {

/// One node of the reference trajectory: position and attitude with their derivatives up to
/// second order, as an external planner gives them (6b).
struct ReferencePoint {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Quat q = quatIdentity();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega_dot = Eigen::Vector3d::Zero();
};

/// How the command of a step was obtained when no fresh hard-constrained plan was available.
/// The policy is the user's (Config): relax the FoV rows (exact L1, `rti.soften`), replay the
/// last feasible plan (`max_plan_replay_steps`), then steer the thrusts to hover.
enum class Fallback {
  None,         ///< the hard QP was solved; the plan is new
  SoftenedFov,  ///< the hard QP was infeasible; FoV rows relaxed (exact L1), plan new
  FovRecovery,  ///< a feature far out of view: its plan must end in view (terminal rows only)
  PlanReplay,   ///< no new plan: the previous plan's input for this sample is replayed
  Hover,        ///< replay exhausted: u_0 steers the thrusts to level hover
};

inline const char* toString(Fallback f) noexcept {
  switch (f) {
    case Fallback::None:
      return "None";
    case Fallback::SoftenedFov:
      return "SoftenedFov";
    case Fallback::FovRecovery:
      return "FovRecovery";
    case Fallback::PlanReplay:
      return "PlanReplay";
    case Fallback::Hover:
      return "Hover";
  }
  return "Unknown";
}

/// Flags of the inputs the controller rejected or repaired since the previous feedback.
enum ControllerEvent : unsigned {
  kEventNone = 0,
  kReferenceRejected = 1u << 0,    ///< non-finite reference or zero/far-from-unit quaternion
  kReferenceNormalized = 1u << 1,  ///< a near-unit reference quaternion was normalised
  kFeatureRejected = 1u << 2,      ///< non-finite feature, or behind / at the camera centre
  kMeasurementRejected = 1u << 3,  ///< non-finite or off-manifold state (InvalidMeasurement)
  kQpCapped = 1u << 4,             ///< the QP stopped at its iteration cap or time budget
  kCommandClipped = 1u << 5,       ///< u_0 was clipped into the rate bounds
  kReferenceClamped = 1u << 6,     ///< a node's reference was pulled to max_position_error
  kFovRecovery = 1u << 7,          ///< a pair's visibility is being recovered (see Config)
};

/// One entry of the controller's event log (steps that were not a plain Solved step).
struct ControllerEventRecord {
  long step = 0;
  Status status = Status::Solved;
  Fallback fallback = Fallback::None;
  unsigned events = kEventNone;
};

/// Statistics of the last control step.
struct ControllerInfo {
  long step = 0;  ///< number of feedback calls so far
  Fallback fallback = Fallback::None;
  unsigned events = kEventNone;  ///< ControllerEvent flags of this step
  Status status = Status::NotPrepared;
  double prepare_time_us = 0.0;
  double feedback_time_us = 0.0;
  int qp_iterations = 0;  ///< feedback + predictive QP in prepare
  bool softened = false;  ///< FoV rows were relaxed (exact L1) this step
  double slack_total = 0.0;
  bool command_clipped = false;   ///< u_0 was outside the rate bounds at the measured gamma
  bool hover_fallback = false;    ///< no usable plan: u_0 steers the thrusts to hover
  int failed_steps = 0;           ///< consecutive steps without a new plan
  unsigned recovering_pairs = 0;  ///< bit j: pair j in visibility recovery this step
  /// Largest max(|x/z| - tan a_h, |y/z| - tan a_v) over the FoV-constrained pairs at the state
  /// the plan starts from (<= 0: all in view; +inf: a feature behind its camera).
  double fov_violation = 0.0;
  RtiInfo rti;  ///< the driver's own statistics
};

template <int NumRotors, int NumPairs, int Horizon, bool StateDependentRates = false>
class PerceptiveController {
 public:
  using Model = Gtmr<NumRotors>;
  using Ocp = GtmrOcp<NumRotors, NumPairs, Horizon, StateDependentRates>;
  using Solver = RtiSolver<Ocp>;
  using State = typename Model::State;
  using Input = typename Model::Input;
  using Thrusts = typename Model::Thrusts;
  using Param = typename Ocp::Param;
  static constexpr int kHorizon = Horizon;
  static constexpr int kNumPairs = NumPairs;
  static constexpr int kNumRotors = NumRotors;
  static constexpr double kMinFeatureDepth = 1e-3;  ///< [m] along the optical axis
  static constexpr int kEventLogSize = 64;
  static constexpr double kMaxRecoveryHorizons = 8.0;  ///< slowest recovery funnel
  static_assert(NumPairs <= 32, "ControllerInfo::recovering_pairs holds 32 pairs");

  struct Config {
    GtmrParameters vehicle;
    double dt = 0.05;            ///< shooting interval [s]
    int substeps = 1;            ///< RK4 steps per interval
    double sample_time = 0.002;  ///< period of the feedback calls [s] (500 Hz)
    GtmrWeights weights;
    std::vector<CameraConfig> cameras;
    std::vector<PairConfig> pairs;
    int qp_max_iterations = 200;
    double qp_time_budget_us = 0.0;  ///< <= 0: none
    /// After this many consecutive steps without a new plan the previous plan is no longer
    /// replayed: u_0 steers the thrusts towards the level-hover thrusts instead.
    int max_plan_replay_steps = 10;
    double hover_fallback_time_constant = 0.1;  ///< [s] of that steering
    /// Reference governor: a node's position reference farther than this from the planned
    /// position is pulled to this distance along the same direction (kReferenceClamped), so
    /// that a reference jump (10 m) produces the motion of a moderate one instead of a plan
    /// that races off. <= 0: off.
    double max_position_error = 1.0;
    /// Terminal FoV rows at the hover attitude (Auto: when the vehicle is under-actuated);
    /// see GtmrOcp::setTerminalHoverFov.
    TerminalFov terminal_fov = TerminalFov::Auto;
    /// Visibility recovery: a pair whose feature is farther out of view than this at the state
    /// the plan starts from (max(|x/z| - tan a_h, |y/z| - tan a_v), the FoV's normalised
    /// violation) keeps only its terminal FoV rows until the feature is back in view: the plan
    /// may pass out of view and must end in view. Without it the stage rows of the first nodes
    /// cannot hold, and the relaxed (L1) plans minimise the violation at the first nodes by
    /// tilting as fast as the rotors allow, which from a large violation flips the vehicle
    /// (docs/robustness.md). <= 0: off.
    double fov_recovery_threshold = 0.1;
    RtiSettings rti;  ///< advanced: shift strategy, QP start, softening penalty
  };

  /// Invariant: model_, ocp_ and rti_ refer to each other and to nothing else; params_ holds
  /// the reference of every node and features_ the world feature of every pair.
  explicit PerceptiveController(const Config& config);

  // The OCP and the solver keep pointers to members: not copyable, not movable.
  PerceptiveController(const PerceptiveController&) = delete;
  PerceptiveController& operator=(const PerceptiveController&) = delete;

  /// First plan: the state x held with zero thrust rates over the horizon.
  void reset(const State& x);

  /// Reference of node k (0..Horizon), for the horizon that starts at the next measurement.
  /// A non-finite node, or a quaternion whose norm is not within 0.1 of 1, is rejected (the
  /// node keeps its previous reference; kReferenceRejected); a near-unit one is normalised.
  bool setReference(int k, const ReferencePoint& r) noexcept {
    if (k < 0 || k > Horizon) return false;
    const double qn = r.q.norm();
    if (!r.p.allFinite() || !r.q.allFinite() || !r.v.allFinite() || !r.omega.allFinite() ||
        !r.a.allFinite() || !r.omega_dot.allFinite() || !(std::abs(qn - 1.0) <= 0.1)) {
      pending_events_ |= kReferenceRejected;
      return false;
    }
    if (std::abs(qn - 1.0) > 1e-9) pending_events_ |= kReferenceNormalized;
    Param& p = params_[k];
    p.template segment<3>(Ocp::kPp) = r.p;
    p.template segment<4>(Ocp::kPq) = r.q / qn;
    p.template segment<3>(Ocp::kPv) = r.v;
    p.template segment<3>(Ocp::kPw) = r.omega;
    p.template segment<3>(Ocp::kPa) = r.a;
    p.template segment<3>(Ocp::kPwd) = r.omega_dot;
    return true;
  }

  /// World position (and velocity, for a moving target) of the feature of pair j; node k
  /// predicts it at p + v k dt.
  /// A non-finite position or velocity is rejected (kFeatureRejected; the previous one stays).
  bool setFeatureWorld(int j, const Eigen::Vector3d& p_world,
                       const Eigen::Vector3d& v_world = Eigen::Vector3d::Zero()) noexcept {
    if (j < 0 || j >= NumPairs) return false;
    if (!p_world.allFinite() || !v_world.allFinite()) {
      pending_events_ |= kFeatureRejected;
      return false;
    }
    feature_p_[j] = p_world;
    feature_v_[j] = v_world;
    return true;
  }

  /// The feature of pair j from its camera-frame estimate s (the EKF's state), turned into a
  /// world position with the vehicle pose x and the camera extrinsics.
  /// Rejected (kFeatureRejected) when s is not finite or not in front of the camera
  /// (z <= kMinFeatureDepth), or when the pose in x is not usable.
  bool setFeatureFromCamera(int j, const Eigen::Vector3d& s_camera, const State& x,
                            const Eigen::Vector3d& v_world = Eigen::Vector3d::Zero()) noexcept {
    if (j < 0 || j >= NumPairs) return false;
    const Quat q = x.template segment<4>(Model::kQ);
    const double qn = q.norm();
    if (!s_camera.allFinite() || !(s_camera.z() > kMinFeatureDepth) ||
        !x.template head<7>().allFinite() || !(qn > 0.5)) {
      pending_events_ |= kFeatureRejected;
      return false;
    }
    const CameraExtrinsics& e = ocp_.pairExtrinsics(j);
    const Eigen::Matrix3d R = quatToRotation(q / qn);
    return setFeatureWorld(j, x.template segment<3>(Model::kP) + R * (e.R_BC * s_camera + e.p_BC),
                           v_world);
  }

  /// A lost feature: its pair keeps neither FoV rows nor perception cost until re-activated.
  void setPairActive(int j, bool active) noexcept {
    if (j >= 0 && j < NumPairs) ocp_.setPairActive(j, active);
  }

  /// Preparation phase: linearise and condense around the shifted plan (before measuring).
  Status prepare() noexcept;

  /// Feedback phase: the QP for the measured x; the command is finite and inside the rate
  /// bounds at the measured thrusts whatever the status.
  Status feedback(const State& x) noexcept;

  /// Event log: the last kEventLogSize steps that were not plain Solved steps (or had an input
  /// rejected), oldest first (i = 0 .. eventCount() - 1). Fixed storage, no allocation.
  int eventCount() const noexcept { return event_count_; }
  const ControllerEventRecord& event(int i) const noexcept {
    const int first = (event_head_ - event_count_ + kEventLogSize) % kEventLogSize;
    return events_[(first + std::clamp(i, 0, kEventLogSize - 1)) % kEventLogSize];
  }

  /// prepare() then feedback(x).
  Status step(const State& x) noexcept;

  const Input& command() const noexcept { return command_; }
  /// Predicted state of node k (0..Horizon) of the current plan; its gamma is the thrust.
  const State& predictedState(int k) const noexcept { return rti_.states()[k]; }
  const Input& predictedInput(int k) const noexcept { return rti_.inputs()[k]; }
  const ControllerInfo& info() const noexcept { return info_; }
  const Model& model() const noexcept { return model_; }
  const Ocp& ocp() const noexcept { return ocp_; }
  const Solver& solver() const noexcept { return rti_; }

 private:
  static RtiSettings makeSettings(const Config& c) {
    if (c.qp_max_iterations < 1)
      throw std::invalid_argument("qp_max_iterations: must be >= 1, got " +
                                  std::to_string(c.qp_max_iterations));
    if (!(c.sample_time > 0.0) || c.sample_time > c.dt + 1e-12)
      throw std::invalid_argument("sample_time: must be in (0, dt], got " +
                                  std::to_string(c.sample_time));
    RtiSettings s = c.rti;
    // The plan moves by one interval per call only when the loop runs at the interval rate; at
    // 500 Hz with 50 ms intervals the previous plan, unshifted, is the right initial guess (a
    // whole-interval shift every 2 ms would run the plan 25 times too fast).
    if (c.sample_time < 0.5 * c.dt) s.shift = ShiftStrategy::None;
    s.qp.max_iterations = c.qp_max_iterations;
    s.qp.time_budget_us = c.qp_time_budget_us;
    return s;
  }

  // Visibility recovery per pair, from the state the plan starts from. A pair whose feature is
  // more than the threshold out of view gets a funnel: its FoV rows (multiplied form) may
  // exceed 0 by m0 (1 - (t / T)^2) at time t after the start, m0 the largest row at the start,
  // so the plan must bring the feature into view within T rather than at the first nodes, where
  // it cannot (the quadratic start leaves the vehicle the time to accelerate). When the state is
  // above the funnel (the vehicle fell behind) the funnel's clock is set back to where it meets
  // the state; a step whose plan needed the L1 relaxation on top of the funnel slows it
  // (T x 1.5, up to kMaxRecoveryHorizons horizons). It closes at T.
  void updateRecovery() noexcept {
    const State& x0 = rti_.states()[0];
    const Quat q = x0.template segment<4>(Model::kQ);
    const bool usable = x0.template head<7>().allFinite() && q.norm() > 0.5;
    const Eigen::Matrix3d R = usable ? quatToRotation(q.normalized()) : Eigen::Matrix3d::Identity();
    const double dt = ocp_.dt(), T0 = Horizon * dt;
    constexpr double kInf = std::numeric_limits<double>::infinity();
    double worst = -std::numeric_limits<double>::infinity();
    for (int j = 0; j < NumPairs; ++j) {
      double& t = recovery_time_[j];
      double& m0 = recovery_m0_[j];
      double& T = recovery_T_[j];
      const auto start = [&](double m) {  // a funnel from m, closing in one horizon
        t = 0.0;
        m0 = m;
        T = T0;
      };
      if (!ocp_.pairConstrained(j) || !usable || fov_recovery_threshold_ <= 0.0) t = -1.0;
      if (ocp_.pairConstrained(j) && usable) {
        const Eigen::Vector3d s = featureInCamera(
            ocp_.pairExtrinsics(j), x0.template segment<3>(Model::kP), R, feature_p_[j]);
        const double v = ocp_.pairFov(j).violation(s);
        worst = std::max(worst, v);
        if (fov_recovery_threshold_ > 0.0) {
          typename FieldOfView::Rows rows;
          ocp_.pairFov(j).rows(s, rows);
          const double m = rows.maxCoeff();
          if (t >= T) t = -1.0;  // the funnel has closed
          if (!(s.z() > 0.0)) {
            // Behind the camera the rows' linearisation points the plan at the feature (to
            // shorten the negative depth) rather than turning the camera: no rows (cost terms
            // only) until the feature is in front of the camera again.
            start(kInf);
          } else if ((t < 0.0 && v > fov_recovery_threshold_) ||  // out of view: start
                     (t >= 0.0 && m0 == kInf)) {  // in front again: a funnel from here
            start(m);
          } else if (t >= 0.0 && m > funnel(m0, t, T)) {  // behind: the funnel waits
            t = m >= m0 ? 0.0 : T * std::sqrt(1.0 - m / m0);
            m0 = std::max(m0, m);
          }
        }
      }
      for (int k = 0; k <= Horizon; ++k)
        ocp_.setPairFovRelaxation(j, k, t >= 0.0 ? funnel(m0, t + k * dt, T) : 0.0);
    }
    // No constrained pair: nothing out of view.
    info_.fov_violation = worst == -std::numeric_limits<double>::infinity() ? 0.0 : worst;
  }
  // The pairs with a recovery funnel (bit j: pair j).
  unsigned recoveringPairs() const noexcept {
    unsigned mask = 0;
    for (int j = 0; j < NumPairs; ++j) {
      if (recovery_time_[j] >= 0.0) mask |= 1u << j;
    }
    return mask;
  }
  static double funnel(double m0, double t, double T) noexcept {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    const double r = t / T;
    return m0 == kInf ? kInf : r >= 1.0 ? 0.0 : m0 * (1.0 - r * r);
  }

  // First-order steering of every thrust towards its level-hover value.
  void hoverCommand(const State& x) noexcept {
    for (int i = 0; i < NumRotors; ++i) {
      const double g = x(Model::kG + i);
      command_(i) = std::isfinite(g) ? (hover_thrusts_(i) - g) / hover_tau_ : 0.0;
    }
  }

  // Keeps u_0 finite and inside (7f) at the measured thrusts (zero when x itself is unusable).
  bool clipCommand(const State& x) noexcept {
    bool clipped = false;
    const auto& l = model_.parameters().limits;
    for (int i = 0; i < NumRotors; ++i) {
      double g = x(Model::kG + i);
      if (!std::isfinite(g)) g = 0.5 * (l.gamma_min[i] + l.gamma_max[i]);
      double lo, hi, dlo, dhi;
      l.rateBounds(i, g, lo, hi, dlo, dhi);
      const double u = std::isfinite(command_(i)) ? command_(i) : 0.0;
      const double clamped = std::min(std::max(u, lo), hi);
      if (clamped != command_(i)) clipped = true;
      command_(i) = clamped;
    }
    return clipped;
  }

  Model model_;
  Ocp ocp_;
  Solver rti_;
  std::array<Param, Horizon + 1> params_{};
  std::array<Eigen::Vector3d, (NumPairs > 0 ? NumPairs : 1)> feature_p_{}, feature_v_{};
  Input command_ = Input::Zero();
  Thrusts hover_thrusts_ = Thrusts::Zero();
  int max_plan_replay_steps_ = 10;
  double max_position_error_ = 1.0;
  double fov_recovery_threshold_ = 0.1;
  double step_time_ = 0.002;  // time between feedback calls as the plan sees it [s]
  // Per pair: time since the recovery funnel started (< 0: none) and its initial row value.
  std::array<double, (NumPairs > 0 ? NumPairs : 1)> recovery_time_{}, recovery_m0_{}, recovery_T_{};
  double hover_tau_ = 0.1;
  ControllerInfo info_;
  bool prepared_ = false;
  long step_ = 0;
  unsigned pending_events_ = kEventNone;
  std::array<ControllerEventRecord, kEventLogSize> events_{};
  int event_head_ = 0;
  int event_count_ = 0;
};

// The members that run the solver are defined out of the class, so that an explicit
// instantiation declaration (below) keeps a translation unit from instantiating them: members
// defined in the class are inline, and inline members are instantiated wherever they are used.

template <int NumRotors, int NumPairs, int Horizon, bool StateDependentRates>
PerceptiveController<NumRotors, NumPairs, Horizon, StateDependentRates>::PerceptiveController(
    const Config& config)
    : model_(config.vehicle),
      ocp_(model_, config.dt, config.substeps, config.weights, config.cameras, config.pairs),
      rti_(ocp_, makeSettings(config)) {
  if (config.terminal_fov != TerminalFov::Auto)
    ocp_.setTerminalHoverFov(config.terminal_fov == TerminalFov::HoverAttitude);
  for (int k = 0; k <= Horizon; ++k) setReference(k, ReferencePoint{});
  for (int j = 0; j < NumPairs; ++j) setFeatureWorld(j, Eigen::Vector3d::UnitX());
  if (config.max_plan_replay_steps < 0)
    throw std::invalid_argument("max_plan_replay_steps: must be >= 0");
  if (!(config.hover_fallback_time_constant > 0.0))
    throw std::invalid_argument("hover_fallback_time_constant: must be > 0");
  if (!std::isfinite(config.max_position_error))
    throw std::invalid_argument("max_position_error: must be finite (<= 0 disables it)");
  max_position_error_ = config.max_position_error;
  if (!(config.fov_recovery_threshold == config.fov_recovery_threshold))
    throw std::invalid_argument("fov_recovery_threshold: must not be NaN (<= 0 disables it)");
  fov_recovery_threshold_ = config.fov_recovery_threshold;
  step_time_ = config.sample_time < 0.5 * config.dt ? config.sample_time : config.dt;
  max_plan_replay_steps_ = config.max_plan_replay_steps;
  hover_tau_ = config.hover_fallback_time_constant;
  model_.hoverThrusts(quatIdentity(), hover_thrusts_);
  reset(Model::makeState(Eigen::Vector3d::Zero(), quatIdentity(), hover_thrusts_));
}

template <int NumRotors, int NumPairs, int Horizon, bool StateDependentRates>
void PerceptiveController<NumRotors, NumPairs, Horizon, StateDependentRates>::reset(
    const State& x) {
  rti_.initialize(x, Input::Zero());
  for (int j = 0; j < NumPairs; ++j) {
    recovery_time_[j] = -1.0;
    for (int k = 0; k <= Horizon; ++k) ocp_.setPairFovRelaxation(j, k, 0.0);
  }
  command_.setZero();
  prepared_ = false;
}

template <int NumRotors, int NumPairs, int Horizon, bool StateDependentRates>
Status PerceptiveController<NumRotors, NumPairs, Horizon, StateDependentRates>::prepare() noexcept {
  for (int k = 0; k <= Horizon; ++k) {
    for (int j = 0; j < NumPairs; ++j) {
      params_[k].template segment<3>(Ocp::kPfeat + 6 * j) =
          feature_p_[j] + (k * ocp_.dt()) * feature_v_[j];
      params_[k].template segment<3>(Ocp::kPfeat + 6 * j + 3) = feature_v_[j];
    }
    if (max_position_error_ > 0.0) {
      const Eigen::Vector3d plan_p = rti_.states()[k].template segment<3>(Model::kP);
      const Eigen::Vector3d e = params_[k].template segment<3>(Ocp::kPp) - plan_p;
      const double d = e.norm();
      if (d > max_position_error_ && plan_p.allFinite()) {
        Param clamped = params_[k];
        clamped.template segment<3>(Ocp::kPp) = plan_p + (max_position_error_ / d) * e;
        pending_events_ |= kReferenceClamped;
        rti_.setParameter(k, clamped);
        continue;
      }
    }
    rti_.setParameter(k, params_[k]);
  }
  updateRecovery();
  const Status s = rti_.prepare();
  prepared_ = true;
  info_.status = s;
  return s;
}

template <int NumRotors, int NumPairs, int Horizon, bool StateDependentRates>
Status PerceptiveController<NumRotors, NumPairs, Horizon, StateDependentRates>::feedback(
    const State& x) noexcept {
  if (!prepared_) prepare();
  prepared_ = false;
  const Status s = rti_.feedback(x, command_);
  const RtiInfo& ri = rti_.info();
  info_.failed_steps = planUpdated(s) ? 0 : info_.failed_steps + 1;
  info_.hover_fallback = info_.failed_steps > max_plan_replay_steps_;
  if (info_.hover_fallback) hoverCommand(x);
  // A plan that cannot be linearised is replaced by one at the measurement.
  if ((s == Status::LinearizationFailed || info_.hover_fallback) && x.allFinite()) {
    State xs = x;
    xs.template segment<4>(Model::kQ).normalize();
    if (xs.allFinite()) rti_.initialize(xs, Input::Zero());
  }
  info_.status = s;
  info_.step = ++step_;
  info_.recovering_pairs = recoveringPairs();
  for (int j = 0; j < NumPairs; ++j) {
    if (recovery_time_[j] < 0.0) continue;
    recovery_time_[j] += step_time_;
    // Softened on top of the funnel: it closes too fast for this vehicle; slow it down.
    if (ri.softened && recovery_T_[j] < kMaxRecoveryHorizons * Horizon * ocp_.dt()) {
      const double T = std::min(1.5 * recovery_T_[j], kMaxRecoveryHorizons * Horizon * ocp_.dt());
      recovery_time_[j] *= T / recovery_T_[j];  // same point of the funnel
      recovery_T_[j] = T;
    }
  }
  info_.fallback = info_.hover_fallback          ? Fallback::Hover
                   : !planUpdated(s)             ? Fallback::PlanReplay
                   : info_.recovering_pairs != 0 ? Fallback::FovRecovery
                   : s == Status::SolvedSoftened ? Fallback::SoftenedFov
                                                 : Fallback::None;
  info_.rti = ri;
  info_.prepare_time_us = ri.prepare_time_us;
  info_.feedback_time_us = ri.feedback_time_us;
  info_.qp_iterations = ri.qp_iterations + ri.prepare_qp_iterations;
  info_.softened = ri.softened;
  info_.slack_total = ri.slack_total;
  info_.command_clipped = clipCommand(x);
  unsigned ev = pending_events_;
  pending_events_ = kEventNone;
  if (s == Status::InvalidMeasurement) ev |= kMeasurementRejected;
  if (ri.qp_status == qp::QpStatus::IterationLimit) ev |= kQpCapped;
  if (info_.command_clipped) ev |= kCommandClipped;
  if (info_.recovering_pairs != 0) ev |= kFovRecovery;
  info_.events = ev;
  if (s != Status::Solved || ev != kEventNone) {
    events_[event_head_] = {step_, s, info_.fallback, ev};
    event_head_ = (event_head_ + 1) % kEventLogSize;
    if (event_count_ < kEventLogSize) ++event_count_;
  }
  return s;
}

template <int NumRotors, int NumPairs, int Horizon, bool StateDependentRates>
Status PerceptiveController<NumRotors, NumPairs, Horizon, StateDependentRates>::step(
    const State& x) noexcept {
  prepare();
  return feedback(x);
}
}  // namespace pnmpc

// A build that compiles some configurations once (CMake target pnmpc_controllers, see
// cmake/pnmpcControllers.cmake) names a file of `extern template class ...;` lines here; every
// translation unit that includes this header then links to those instead of compiling its own.
#ifdef PNMPC_PREBUILT_CONTROLLERS
#include PNMPC_PREBUILT_CONTROLLERS
#endif
