// The bad-input catalogue (robustness issue): every case is answered by a status, a finite
// command inside the rate bounds, and an entry in the controller's event log; nothing throws
// (the loop API is noexcept: an exception would terminate the test binary).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/control_fixtures.hpp"
#include "pnmpc/control/controller.hpp"
#include "pnmpc/perception/feature_ekf.hpp"

namespace pnmpc {
namespace {

using C = PerceptiveController<4, 2, 20>;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;
const Eigen::Vector3d kWall(6.0, 0.0, 1.0), kGround(0.0, 0.0, 0.0);

C::Config config() {
  C::Config cfg;
  cfg.vehicle = presets::quadrotorX();
  cfg.dt = 0.1;
  cfg.cameras = {test::frontCamera(), test::downCamera()};
  for (CameraConfig& c : cfg.cameras) c.fov_margin = 0.05;
  cfg.pairs = {{0}, {1}};
  return cfg;
}

// A controller hovering at (0, 0, 1) with both markers in view, and its plant.
struct Loop {
  explicit Loop(const C::Config& cfg = config()) : ctrl(cfg), plant(ctrl.model(), 0.002, 1) {
    Gtmr<4>::Thrusts g;
    ctrl.model().hoverThrusts(quatIdentity(), g);
    x = Gtmr<4>::makeState(Eigen::Vector3d(0, 0, 1), quatIdentity(), g);
    ctrl.reset(x);
    ref.p = Eigen::Vector3d(0, 0, 1);
    setReference(ref);
    ctrl.setFeatureWorld(0, kWall);
    ctrl.setFeatureWorld(1, kGround);
  }
  void setReference(const ReferencePoint& r) {
    for (int k = 0; k <= C::kHorizon; ++k) ctrl.setReference(k, r);
  }
  // One step with the measurement `meas` (the plant integrates from the true state).
  Status step(const C::State& meas) {
    const Status s = ctrl.step(meas);
    checkCommand();
    C::State xn;
    plant.integrate(x, ctrl.command(), xn);
    x = xn;
    return s;
  }
  Status step() { return step(x); }
  // The command is finite and inside the rate bounds at the true thrusts.
  void checkCommand() {
    const C::Input& u = ctrl.command();
    ASSERT_TRUE(u.allFinite()) << u.transpose();
    const auto& lim = ctrl.model().parameters().limits;
    for (int i = 0; i < 4; ++i) {
      EXPECT_GE(u(i), lim.rate_min[i] - 1e-9);
      EXPECT_LE(u(i), lim.rate_max[i] + 1e-9);
    }
  }
  bool logged(Status s) const {
    for (int i = 0; i < ctrl.eventCount(); ++i)
      if (ctrl.event(i).status == s) return true;
    return false;
  }
  bool loggedEvent(unsigned flag) const {
    for (int i = 0; i < ctrl.eventCount(); ++i)
      if ((ctrl.event(i).events & flag) != 0) return true;
    return false;
  }
  C ctrl;
  Rk4<Gtmr<4>> plant;
  C::State x;
  ReferencePoint ref;
};

// ---- the measured state -------------------------------------------------------------------

struct BadState {
  const char* name;
  std::function<void(C::State&)> corrupt;
};

class BadMeasurement : public ::testing::TestWithParam<int> {};

const std::vector<BadState>& badStates() {
  static const std::vector<BadState> cases = {
      {"NaN position", [](C::State& x) { x(0) = kNaN; }},
      {"Inf position", [](C::State& x) { x(2) = kInf; }},
      {"NaN quaternion", [](C::State& x) { x(Gtmr<4>::kQ + 1) = kNaN; }},
      {"zero quaternion", [](C::State& x) { x.segment<4>(Gtmr<4>::kQ).setZero(); }},
      {"quaternion of norm 1.5", [](C::State& x) { x.segment<4>(Gtmr<4>::kQ) *= 1.5; }},
      {"NaN velocity", [](C::State& x) { x(Gtmr<4>::kV) = kNaN; }},
      {"-Inf body rate", [](C::State& x) { x(Gtmr<4>::kW + 2) = -kInf; }},
      {"NaN thrust", [](C::State& x) { x(Gtmr<4>::kG + 3) = kNaN; }},
  };
  return cases;
}

TEST_P(BadMeasurement, IsRejectedWithABoundedCommandAndLogged) {
  const BadState& c = badStates()[GetParam()];
  SCOPED_TRACE(c.name);
  Loop L;
  for (int i = 0; i < 20; ++i) L.step();
  C::State bad = L.x;
  c.corrupt(bad);
  EXPECT_EQ(L.step(bad), Status::InvalidMeasurement);
  EXPECT_EQ(L.ctrl.info().fallback, Fallback::PlanReplay);
  EXPECT_NE(L.ctrl.info().events & kMeasurementRejected, 0u);
  EXPECT_TRUE(L.logged(Status::InvalidMeasurement));
  // The next good measurement is used again.
  EXPECT_EQ(L.step(), Status::Solved);
  EXPECT_EQ(L.ctrl.info().fallback, Fallback::None);
}

INSTANTIATE_TEST_SUITE_P(Catalogue, BadMeasurement, ::testing::Range(0, 8));

TEST(BadInput, NearUnitQuaternionIsProjectedNotRejected) {
  Loop L;
  C::State x = L.x;
  x.segment<4>(Gtmr<4>::kQ) *= 1.001;
  EXPECT_EQ(L.step(x), Status::Solved);
  EXPECT_TRUE(L.ctrl.solver().info().measurement_renormalized);
}

TEST(BadInput, MeasurementsLostLongerThanTheReplayEndInTheHoverFallbackAndRecover) {
  Loop L;
  for (int i = 0; i < 20; ++i) L.step();
  C::State bad = L.x;
  bad(0) = kNaN;
  int replay = 0, hover = 0;
  for (int i = 0; i < 30; ++i) {
    EXPECT_EQ(L.step(bad), Status::InvalidMeasurement);
    if (L.ctrl.info().fallback == Fallback::PlanReplay) ++replay;
    if (L.ctrl.info().fallback == Fallback::Hover) ++hover;
  }
  EXPECT_EQ(replay, 10) << "max_plan_replay_steps";
  EXPECT_EQ(hover, 20);
  for (int i = 0; i < 200; ++i) L.step();
  EXPECT_EQ(L.ctrl.info().status, Status::Solved);
  EXPECT_LT((L.x.segment<3>(0) - L.ref.p).norm(), 0.05) << "back at the reference";
}

// ---- the reference ------------------------------------------------------------------------

TEST(BadInput, NonFiniteOrNonUnitReferencesAreRejectedAndTheOldOneKept) {
  struct Case {
    const char* name;
    std::function<void(ReferencePoint&)> corrupt;
  };
  const Case cases[] = {
      {"NaN position", [](ReferencePoint& r) { r.p.x() = kNaN; }},
      {"Inf velocity", [](ReferencePoint& r) { r.v.y() = kInf; }},
      {"NaN angular acceleration", [](ReferencePoint& r) { r.omega_dot.z() = kNaN; }},
      {"zero quaternion", [](ReferencePoint& r) { r.q.setZero(); }},
      {"quaternion of norm 2", [](ReferencePoint& r) { r.q *= 2.0; }},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    Loop L;
    ReferencePoint r = L.ref;
    c.corrupt(r);
    EXPECT_FALSE(L.ctrl.setReference(5, r));
    EXPECT_EQ(L.step(), Status::Solved);
    EXPECT_NE(L.ctrl.info().events & kReferenceRejected, 0u);
    EXPECT_TRUE(L.loggedEvent(kReferenceRejected));
    for (int i = 0; i < 100; ++i) L.step();
    EXPECT_LT((L.x.segment<3>(0) - L.ref.p).norm(), 1e-3) << "still holding the old reference";
  }
}

TEST(BadInput, NearUnitReferenceQuaternionIsNormalised) {
  Loop L;
  ReferencePoint r = L.ref;
  r.q *= 1.05;
  EXPECT_TRUE(L.ctrl.setReference(3, r));
  EXPECT_EQ(L.step(), Status::Solved);
  EXPECT_NE(L.ctrl.info().events & kReferenceNormalized, 0u);
}

TEST(BadInput, OutOfRangeIndicesAreIgnored) {
  Loop L;
  EXPECT_FALSE(L.ctrl.setReference(-1, L.ref));
  EXPECT_FALSE(L.ctrl.setReference(C::kHorizon + 1, L.ref));
  EXPECT_FALSE(L.ctrl.setFeatureWorld(2, kWall));
  EXPECT_FALSE(L.ctrl.setFeatureWorld(-1, kWall));
  EXPECT_FALSE(L.ctrl.setFeatureFromCamera(7, Eigen::Vector3d(0, 0, 1), L.x));
  L.ctrl.setPairActive(9, false);
  EXPECT_EQ(L.step(), Status::Solved);
}

// A 10 m jump: the governor (max_position_error) turns it into a moderate chase, the commands
// stay bounded, nearly every step is planned, and the hard FoV rows keep the ground marker in
// view. Without the governor the same run reached 11 m/s and lost the marker.
TEST(BadInput, TenMetreReferenceJumpIsGovernedAndKeepsVisibility) {
  C::Config cfg = config();
  cfg.qp_max_iterations = 1000;
  Loop L(cfg);
  ReferencePoint r = L.ref;
  r.p = Eigen::Vector3d(10.0, 0.0, 1.0);
  L.setReference(r);
  int no_plan = 0;
  for (int i = 0; i < 1500; ++i) {
    if (!planUpdated(L.step())) ++no_plan;
    ASSERT_TRUE(L.x.allFinite());
  }
  EXPECT_LE(no_plan, 75) << "more than 5 % of the 1500 steps without a new plan";
  EXPECT_TRUE(L.loggedEvent(kReferenceClamped));
  const Eigen::Matrix3d R = quatToRotation(L.x.segment<4>(Gtmr<4>::kQ));
  const Eigen::Vector3d s =
      featureInCamera(L.ctrl.ocp().pairExtrinsics(1), L.x.segment<3>(0), R, kGround);
  EXPECT_LE(Camera(test::downCamera()).fov().violation(s), 0.0);
  EXPECT_LT(L.x.segment<3>(Gtmr<4>::kV).norm(), 2.0) << "a governed chase";
}

TEST(BadInput, HalfTurnYawReferenceGivesBoundedCommands) {
  Loop L;
  ReferencePoint r = L.ref;
  r.q = quatExp(Eigen::Vector3d(0.0, 0.0, kPi));
  L.setReference(r);
  for (int i = 0; i < 1000; ++i) {
    L.step();
    ASSERT_TRUE(L.x.allFinite());
  }
  EXPECT_EQ(L.ctrl.info().fallback == Fallback::Hover, false);
  EXPECT_LT((L.x.segment<3>(0) - L.ref.p).norm(), 0.5) << "position kept while turning";
}

// ---- features -----------------------------------------------------------------------------

TEST(BadInput, NonFiniteWorldFeaturesAreRejected) {
  Loop L;
  EXPECT_FALSE(L.ctrl.setFeatureWorld(0, Eigen::Vector3d(kNaN, 0, 1)));
  EXPECT_FALSE(L.ctrl.setFeatureWorld(1, kGround, Eigen::Vector3d(0, kInf, 0)));
  EXPECT_EQ(L.step(), Status::Solved);
  EXPECT_NE(L.ctrl.info().events & kFeatureRejected, 0u);
  EXPECT_TRUE(L.loggedEvent(kFeatureRejected));
}

TEST(BadInput, CameraFeaturesBehindAtOrNotFiniteAreRejected) {
  const Eigen::Vector3d cases[] = {Eigen::Vector3d(0.0, 0.0, -1.0), Eigen::Vector3d::Zero(),
                                   Eigen::Vector3d(0.1, 0.0, 1e-6),
                                   Eigen::Vector3d(kNaN, 0.0, 1.0)};
  for (const Eigen::Vector3d& s : cases) {
    SCOPED_TRACE(::testing::Message() << s.transpose());
    Loop L;
    EXPECT_FALSE(L.ctrl.setFeatureFromCamera(1, s, L.x));
    EXPECT_EQ(L.step(), Status::Solved);
    EXPECT_NE(L.ctrl.info().events & kFeatureRejected, 0u);
  }
  Loop L;  // a pose that cannot be used
  C::State x = L.x;
  x.segment<4>(Gtmr<4>::kQ).setZero();
  EXPECT_FALSE(L.ctrl.setFeatureFromCamera(1, Eigen::Vector3d(0, 0, 0.95), x));
}

TEST(BadInput, FeatureLostForThreeSecondsThenRegained) {
  Loop L;
  ReferencePoint r = L.ref;
  r.p = Eigen::Vector3d(0.3, 0.2, 1.0);
  L.setReference(r);
  L.ctrl.setPairActive(1, false);
  int no_plan = 0;
  for (int i = 0; i < 1500; ++i)
    if (!planUpdated(L.step())) ++no_plan;
  L.ctrl.setPairActive(1, true);
  for (int i = 0; i < 1000; ++i)
    if (!planUpdated(L.step())) ++no_plan;
  EXPECT_EQ(no_plan, 0);
  const Eigen::Matrix3d R = quatToRotation(L.x.segment<4>(Gtmr<4>::kQ));
  const Eigen::Vector3d s =
      featureInCamera(L.ctrl.ocp().pairExtrinsics(1), L.x.segment<3>(0), R, kGround);
  EXPECT_LE(L.ctrl.ocp().pairFov(1).violation(s), 1e-6) << "back in the tightened FoV";
}

// An outlier detection is stopped by the feature EKF's gate before it reaches the controller.
TEST(BadInput, OutlierDetectionIsGatedByTheFeatureEkf) {
  FeatureEkf<> ekf;
  const Eigen::Matrix3d Sigma = 1e-4 * Eigen::Matrix3d::Identity();
  const Eigen::Vector3d s(0.0, 0.0, 0.95);
  ASSERT_EQ(ekf.initialize(s, Sigma), FeatureEkfStatus::Initialized);
  for (int i = 0; i < 5; ++i) ekf.update(s, Sigma);
  EXPECT_EQ(ekf.update(s + Eigen::Vector3d(1.5, 0.0, 0.0), Sigma),
            FeatureEkfStatus::RejectedOutlier);
  Loop L;
  EXPECT_TRUE(L.ctrl.setFeatureFromCamera(1, ekf.state().head<3>(), L.x));
  EXPECT_EQ(L.step(), Status::Solved);
  EXPECT_LT((ekf.state().head<3>() - s).norm(), 1e-3);
}

// ---- infeasible constraints and capped solvers --------------------------------------------

// The true FoV violation of pair j at the plant's state (the tightened FoV of the OCP):
// max(|x/z| - tan a_h, |y/z| - tan a_v), <= 0 in view, +inf behind the camera.
double trueViolation(const Loop& L, int j, const Eigen::Vector3d& feature) {
  const Eigen::Matrix3d R = quatToRotation(L.x.segment<4>(Gtmr<4>::kQ));
  const Eigen::Vector3d s =
      featureInCamera(L.ctrl.ocp().pairExtrinsics(j), L.x.segment<3>(0), R, feature);
  return L.ctrl.ocp().pairFov(j).violation(s);
}

double tiltOf(const C::State& x) {
  return std::acos(std::min(1.0, quatToRotation(x.segment<4>(Gtmr<4>::kQ))(2, 2)));
}

// The catalogue's infeasible start: the ground marker 56 deg off the down camera's axis (a
// normalised violation of 1.05). Visibility recovery (Config::fov_recovery_threshold) gives the
// pair a funnel instead of hard rows: the first step is a plain solve, and the marker is in view
// within 3 s without relaxed plans, tilt or loss of altitude.
TEST(BadInput, HardFovImpossibleAtTheStartIsRecoveredThroughAFunnel) {
  Loop L;
  const Eigen::Vector3d marker(1.5, 0.0, 0.0);
  L.ctrl.setFeatureWorld(1, marker);
  EXPECT_EQ(L.step(), Status::Solved);
  const ControllerInfo& info = L.ctrl.info();
  EXPECT_EQ(info.fallback, Fallback::FovRecovery);
  EXPECT_EQ(info.recovering_pairs, 2u);
  EXPECT_GT(info.fov_violation, 1.0);
  EXPECT_NE(info.events & kFovRecovery, 0u);
  EXPECT_TRUE(L.loggedEvent(kFovRecovery));
  // The funnel: pair 1's row bound shrinks along the horizon, pair 0 keeps its hard rows.
  for (int k = 1; k <= C::kHorizon; ++k) {
    EXPECT_LE(L.ctrl.ocp().pairFovRelaxation(1, k), L.ctrl.ocp().pairFovRelaxation(1, k - 1));
    EXPECT_EQ(L.ctrl.ocp().pairFovRelaxation(0, k), 0.0);
  }
  EXPECT_GT(L.ctrl.ocp().pairFovRelaxation(1, 0), 0.5);
  int softened = 0, failed = 0;
  double tilt_max = 0.0, z_min = L.x(2), late_violation = -kInf;
  for (int i = 1; i < 3000; ++i) {  // 6 s
    const Status s = L.step();
    softened += L.ctrl.info().softened ? 1 : 0;
    failed += planUpdated(s) ? 0 : 1;
    tilt_max = std::max(tilt_max, tiltOf(L.x));
    z_min = std::min(z_min, L.x(2));
    if (i >= 1500) late_violation = std::max(late_violation, trueViolation(L, 1, marker));
  }
  EXPECT_EQ(softened, 0);
  EXPECT_EQ(failed, 0);
  EXPECT_LT(tilt_max, 20.0 * kPi / 180.0);
  EXPECT_GT(z_min, 0.95);
  EXPECT_LE(late_violation, 1e-3) << "in view from 3 s on";
  EXPECT_LE(trueViolation(L, 0, kWall), 1e-3) << "the wall marker kept";
  EXPECT_EQ(L.ctrl.info().recovering_pairs, 0u) << "the funnel has closed";
  EXPECT_EQ(L.ctrl.info().fallback, Fallback::None);
  EXPECT_LT(L.x.segment<3>(Gtmr<4>::kV).norm(), 0.02) << "at rest";
  EXPECT_LT((L.x.segment<3>(0) - L.ref.p).norm(), 1.0) << "near the reference";
}

// The same start answered by the exact L1 relaxation alone (recovery off), as before the funnel:
// the first step is relaxed and reported so.
TEST(BadInput, HardFovImpossibleAtTheStartWithoutRecoveryIsRelaxed) {
  C::Config cfg = config();
  cfg.qp_max_iterations = 1000;
  cfg.fov_recovery_threshold = 0.0;
  Loop L(cfg);
  L.ctrl.setFeatureWorld(1, Eigen::Vector3d(1.5, 0.0, 0.0));
  EXPECT_EQ(L.step(), Status::SolvedSoftened);
  EXPECT_EQ(L.ctrl.info().fallback, Fallback::SoftenedFov);
  EXPECT_EQ(L.ctrl.info().recovering_pairs, 0u);
  EXPECT_GT(L.ctrl.info().slack_total, 0.0);
  EXPECT_TRUE(L.logged(Status::SolvedSoftened));
}

// Session 5's open bug, fixed: from an infeasible start the relaxed (L1) plans tilted the quad
// to bring the marker into view at the first nodes, which accelerated it away from the marker;
// it flipped at 1.4 s and fell (z = -142 m after 6 s). Flying safely comes before visibility:
// from every infeasible start below the vehicle stays level and at altitude, and regains
// visibility where the feature is in front of the camera. A feature behind its camera (the
// last two) is not chased: the pair has no rows until it is in front again, and the vehicle
// holds the reference.
struct InfeasibleStart {
  const char* name;
  int pair;
  Eigen::Vector3d feature;
  bool regained;  // in view at the end
};

class InfeasibleFovStart : public ::testing::TestWithParam<int> {};

const std::vector<InfeasibleStart>& infeasibleStarts() {
  static const std::vector<InfeasibleStart> cases = {
      {"ground marker 56 deg off the down axis", 1, {1.5, 0.0, 0.0}, true},
      {"ground marker 63 deg off, sideways", 1, {0.0, -2.0, 0.0}, true},
      {"ground marker 72 deg off", 1, {3.0, 0.0, 0.0}, true},
      {"ground marker 80 deg off, diagonal", 1, {4.0, 4.0, 0.0}, true},
      {"marker above the down camera", 1, {0.0, 0.0, 3.0}, false},
      {"wall marker behind the front camera", 0, {-6.0, 0.0, 1.0}, false},
  };
  return cases;
}

TEST_P(InfeasibleFovStart, NeverEndsInAFall) {
  const InfeasibleStart& c = infeasibleStarts()[GetParam()];
  SCOPED_TRACE(c.name);
  Loop L;
  L.ctrl.setFeatureWorld(c.pair, c.feature);
  double z_min = L.x(2), tilt_max = 0.0, dist_max = 0.0;
  int failed = 0, hover = 0;
  for (int i = 0; i < 4000; ++i) {  // 8 s
    const Status s = L.step();
    failed += planUpdated(s) ? 0 : 1;
    hover += L.ctrl.info().fallback == Fallback::Hover ? 1 : 0;
    z_min = std::min(z_min, L.x(2));
    tilt_max = std::max(tilt_max, tiltOf(L.x));
    dist_max = std::max(dist_max, (L.x.segment<3>(0) - L.ref.p).norm());
  }
  EXPECT_GT(z_min, 0.95) << "altitude kept";
  EXPECT_LT(tilt_max, 20.0 * kPi / 180.0) << "attitude kept";
  EXPECT_LT(dist_max, (c.feature - L.ref.p).norm()) << "no runaway: nearer than the feature";
  // The default cap (200 changes) stops a softened QP of the diagonal case once (replayed).
  EXPECT_LE(failed, 5);
  EXPECT_EQ(hover, 0);
  EXPECT_LT(L.x.segment<3>(Gtmr<4>::kV).norm(), 0.5) << "settling";
  if (c.regained) {
    EXPECT_LE(trueViolation(L, c.pair, c.feature), 1e-3) << "back in view";
  } else {
    EXPECT_EQ(trueViolation(L, c.pair, c.feature), kInf) << "still behind the camera";
    EXPECT_NE(L.ctrl.info().recovering_pairs & (1u << c.pair), 0u);
    EXPECT_LT((L.x.segment<3>(0) - L.ref.p).norm(), 0.05) << "holding the reference";
  }
}

INSTANTIATE_TEST_SUITE_P(BadInput, InfeasibleFovStart,
                         ::testing::Range(0, static_cast<int>(infeasibleStarts().size())));

TEST(BadInput, HardFovImpossibleWithoutSofteningReplaysThenHovers) {
  C::Config cfg = config();
  cfg.rti.soften = false;
  cfg.fov_recovery_threshold = 0.0;  // neither relaxation nor recovery
  Loop L(cfg);
  L.ctrl.setFeatureWorld(1, Eigen::Vector3d(1.5, 0.0, 0.0));
  // Infeasibility is proven, or the QP stops at its cap with a row-violating iterate.
  const Status s = L.step();
  EXPECT_TRUE(s == Status::QpInfeasible || s == Status::QpIterationRejected) << toString(s);
  EXPECT_EQ(L.ctrl.info().fallback, Fallback::PlanReplay);
  for (int i = 0; i < 20; ++i) L.step();
  EXPECT_EQ(L.ctrl.info().fallback, Fallback::Hover);
  EXPECT_TRUE(L.logged(s));
  EXPECT_LT((L.x.segment<3>(0) - Eigen::Vector3d(0, 0, 1)).norm(), 0.05) << "hover-safe";
}

TEST(BadInput, QpIterationCapGivesAStatusAndABoundedCommand) {
  C::Config cfg = config();
  cfg.qp_max_iterations = 1;
  Loop L(cfg);
  ReferencePoint r = L.ref;
  r.p = Eigen::Vector3d(1.0, 1.0, 2.0);
  L.setReference(r);
  bool capped = false;
  for (int i = 0; i < 200; ++i) {
    const Status s = L.step();
    if (s == Status::QpIterationLimit || s == Status::QpIterationRejected) capped = true;
    ASSERT_TRUE(L.x.allFinite());
  }
  EXPECT_TRUE(capped);
  EXPECT_TRUE(L.loggedEvent(kQpCapped));
}

TEST(BadInput, QpTimeBudgetGivesAStatusAndABoundedCommand) {
  C::Config cfg = config();
  cfg.qp_time_budget_us = 1e-3;
  Loop L(cfg);
  ReferencePoint r = L.ref;
  r.p = Eigen::Vector3d(1.0, -1.0, 1.5);
  L.setReference(r);
  for (int i = 0; i < 100; ++i) L.step();
  EXPECT_TRUE(L.loggedEvent(kQpCapped));
}

// Hard closed-loop cases under a QP cap of 5 (issue 8, "Bounded time"): a 10 m jump with a
// half-turn yaw from a start where the hard FoV rows cannot hold. The cap is per QP: the
// predictive QP of prepare(), the hard QP of feedback() and, when that is infeasible or capped
// with a row-violating iterate, the softened QP.
TEST(BadInput, QpCapOfFiveHoldsEveryStepOfHardCases) {
  constexpr int kCap = 5;
  for (int variant = 0; variant < 3; ++variant) {
    SCOPED_TRACE(variant == 0 ? "jump" : variant == 1 ? "jump + yaw" : "jump + yaw + FoV start");
    C::Config cfg = config();
    cfg.qp_max_iterations = kCap;
    Loop L(cfg);
    if (variant == 2) L.ctrl.setFeatureWorld(1, Eigen::Vector3d(1.5, 0.0, 0.0));
    ReferencePoint r = L.ref;
    r.p = Eigen::Vector3d(10.0, 0.0, 1.0);
    if (variant >= 1) r.q = quatExp(Eigen::Vector3d(0.0, 0.0, kPi));
    L.setReference(r);
    int capped = 0;
    for (int i = 0; i < 1000; ++i) {
      const Status s = L.step();  // checks the command: finite, inside the rate bounds
      const ControllerInfo& info = L.ctrl.info();
      ASSERT_EQ(info.status, s);
      ASSERT_STRNE(toString(s), "Unknown");
      ASSERT_LE(info.rti.prepare_qp_iterations, kCap) << "step " << i;
      ASSERT_LE(info.rti.qp_iterations, info.softened ? 2 * kCap : kCap) << "step " << i;
      ASSERT_EQ(info.qp_iterations, info.rti.prepare_qp_iterations + info.rti.qp_iterations);
      if ((info.events & kQpCapped) != 0) {
        ++capped;
        EXPECT_TRUE(s == Status::QpIterationLimit || s == Status::QpIterationRejected)
            << toString(s);
      }
      ASSERT_TRUE(L.x.allFinite()) << "step " << i;
    }
    EXPECT_GT(capped, 0) << "the cap of 5 should bind on these cases";
  }
}

TEST(BadInput, NanRecoveryThresholdIsRejectedNamingTheField) {
  C::Config cfg = config();
  cfg.fov_recovery_threshold = kNaN;
  std::string what;
  try {
    C ctrl(cfg);
  } catch (const std::invalid_argument& e) {
    what = e.what();
  }
  EXPECT_NE(what.find("fov_recovery_threshold"), std::string::npos) << what;
}

TEST(BadInput, FeedbackWithoutPrepareStillWorks) {
  Loop L;
  EXPECT_EQ(L.ctrl.feedback(L.x), Status::Solved);
  L.checkCommand();
}

TEST(BadInput, EventLogKeepsTheLastEntriesInOrder) {
  Loop L;
  C::State bad = L.x;
  bad(0) = kNaN;
  for (int i = 0; i < 100; ++i) L.step(bad);
  ASSERT_EQ(L.ctrl.eventCount(), C::kEventLogSize);
  for (int i = 1; i < L.ctrl.eventCount(); ++i)
    EXPECT_EQ(L.ctrl.event(i).step, L.ctrl.event(i - 1).step + 1);
  EXPECT_EQ(L.ctrl.event(L.ctrl.eventCount() - 1).step, L.ctrl.info().step);
}

}  // namespace
}  // namespace pnmpc
