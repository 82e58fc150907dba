// Feature EKF (8)-(9): exact transition Jacobians, NEES consistency on a simulated camera
// motion (30 Hz measurements, 500 Hz prediction), coasting, gating, Lost, bad input, and no
// allocation in predict()/update().
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "perception/fd.hpp"
#include "pnmpc/perception/feature_ekf.hpp"
#include "pnmpc/perception/marker_covariance.hpp"
#include "support/alloc_counter.hpp"

namespace {

using pnmpc::FeatureEkfConfig;
using pnmpc::FeatureEkfStatus;
using pnmpc::MovingFeatureEkf;
using pnmpc::StaticFeatureEkf;
using pnmpc::TrackState;
using Mat6 = Eigen::Matrix<double, 6, 6>;

/// Wilson-Hilferty approximation of the chi-square quantile (accurate to <1% for k >= 10).
double chi2Quantile(double z_p, double k) {
  const double a = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - a + z_p * std::sqrt(a), 3);
}

Mat6 twistCovariance(double sv, double sw) {
  Mat6 S = Mat6::Zero();
  S.diagonal() << sv * sv, sv * sv, sv * sv, sw * sw, sw * sw, sw * sw;
  return S;
}

template <typename Ekf>
void checkTransitionJacobians(const typename Ekf::State& x) {
  const Eigen::Vector3d v(0.4, -0.3, 0.8), w(0.9, -1.2, 0.5);
  const double dt = 0.05;
  typename Ekf::State xn;
  typename Ekf::StateJacobian F;
  typename Ekf::InputJacobian G;
  Ekf::transition(x, v, w, dt, xn, &F, &G);
  constexpr int n = Ekf::kNx;
  const auto fx = [&](const Eigen::Matrix<double, n, 1>& xx) {
    typename Ekf::State out;
    Ekf::transition(xx, v, w, dt, out);
    return out;
  };
  const auto fu = [&](const Eigen::Matrix<double, 6, 1>& u) {
    typename Ekf::State out;
    Ekf::transition(x, u.head<3>(), u.tail<3>(), dt, out);
    return out;
  };
  Eigen::Matrix<double, 6, 1> u;
  u << v, w;
  EXPECT_LT(pnmpc::test::relativeError(F, pnmpc::test::centralDifference<n, n>(fx, x)), 1e-6);
  EXPECT_LT(pnmpc::test::relativeError(G, pnmpc::test::centralDifference<n, 6>(fu, u)), 1e-6);
}

TEST(FeatureEkf, TransitionJacobiansMatchCentralDifferences) {
  checkTransitionJacobians<StaticFeatureEkf>(Eigen::Vector3d(0.3, -0.4, 2.2));
  Eigen::Matrix<double, 6, 1> x;
  x << 0.3, -0.4, 2.2, 0.2, 0.1, -0.3;
  checkTransitionJacobians<MovingFeatureEkf>(x);
}

TEST(FeatureEkf, TransitionMatchesTheContinuousModelToFirstOrder) {
  // s_dot = -v_c - omega_c x s for a world-fixed feature (DESIGN.md).
  const Eigen::Vector3d s(0.3, -0.4, 2.2), v(0.4, -0.3, 0.8), w(0.9, -1.2, 0.5);
  for (double dt : {1e-3, 1e-4}) {
    Eigen::Vector3d sn;
    StaticFeatureEkf::transition(s, v, w, dt, sn);
    const Eigen::Vector3d rate = (sn - s) / dt;
    EXPECT_LT((rate - (-v - w.cross(s))).norm(), 10.0 * dt);
  }
}

/// Camera motion for the consistency tests: smooth twist in the camera frame, pose integrated
/// exactly over fine substeps; a marker fixed (or moving) in the world.
struct CameraMotionSim {
  Eigen::Vector3d p_C = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_WC = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_M{0.2, -0.1, 2.5};
  Eigen::Vector3d v_M = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_WM = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  double t = 0.0;

  static Eigen::Vector3d vc(double t) {
    return {0.3 * std::sin(0.7 * t), 0.2 * std::cos(0.5 * t), 0.1 * std::sin(0.3 * t)};
  }
  static Eigen::Vector3d wc(double t) {
    return {0.3 * std::sin(0.9 * t), 0.4 * std::sin(0.6 * t + 1.0), 0.2 * std::cos(0.4 * t)};
  }
  void step(double dt) {
    const int sub = 10;
    const double h = dt / sub;
    for (int i = 0; i < sub; ++i) {
      const double tm = t + (i + 0.5) * h;  // midpoint twist
      p_C += R_WC * vc(tm) * h;
      R_WC = R_WC * pnmpc::detail::expSO3(wc(tm) * h);
      p_M += v_M * h;
    }
    t += dt;
  }
  Eigen::Vector3d s() const { return R_WC.transpose() * (p_M - p_C); }
  Eigen::Matrix3d R_CM() const { return R_WC.transpose() * R_WM; }
};

const pnmpc::CameraIntrinsics kK{600.0, 600.0, 320.0, 240.0, 640, 480, {}};
constexpr double kMarkerSize = 0.2;
constexpr double kPixelSigma = 1.0;

/// Measurement at the true pose: z ~ N(s, Sigma_M), Sigma_M the full marginal (13') at 1 px.
bool measure(const CameraMotionSim& sim, std::mt19937& rng, Eigen::Vector3d& z,
             Eigen::Matrix3d& Sigma_M) {
  if (pnmpc::markerCovariance(kK, kMarkerSize, sim.R_CM(), sim.s(), kPixelSigma,
                              pnmpc::MarkerCovarianceModel::FullMarginal,
                              Sigma_M) != pnmpc::MarkerCovarianceStatus::Ok) {
    return false;
  }
  std::normal_distribution<double> n01;
  const Eigen::Vector3d n(n01(rng), n01(rng), n01(rng));
  z = sim.s() + Sigma_M.llt().matrixL() * n;
  return true;
}

/// One run: 500 Hz prediction from noisy twist, 30 Hz updates except in [gap_start, gap_end).
/// Records NEES after every update, and in the gap just before measurements would have come.
template <typename Ekf>
std::vector<double> runNees(unsigned seed, double duration, double gap_start, double gap_end,
                            const Eigen::Vector3d& v_M, Ekf& ekf, std::vector<double>* gap_nees,
                            double* max_trace_growth_violation = nullptr,
                            FeatureEkfStatus* first_after_gap = nullptr) {
  bool after_gap_seen = false;
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01;
  CameraMotionSim sim;
  sim.v_M = v_M;
  const double sv = 0.05, sw = 0.02;
  const Mat6 Sigma_u = twistCovariance(sv, sw);
  const double dt = 1.0 / 500.0;
  const int steps = static_cast<int>(std::lround(duration / dt));
  std::vector<double> nees;
  double next_meas = 0.0;
  double last_trace = 0.0;
  for (int k = 0; k <= steps; ++k) {
    const double t = k * dt;
    if (t + 1e-12 >= next_meas) {
      next_meas += 1.0 / 30.0;
      const Eigen::Vector3d e = sim.s() - ekf.position();
      const bool in_gap = t >= gap_start && t < gap_end;
      if (in_gap) {
        if (gap_nees != nullptr && ekf.initialized()) {
          gap_nees->push_back(e.dot(ekf.positionCovariance().llt().solve(e)));
        }
      } else {
        Eigen::Vector3d z;
        Eigen::Matrix3d Sigma_M;
        if (measure(sim, rng, z, Sigma_M)) {
          const FeatureEkfStatus st = ekf.update(z, Sigma_M);
          if (t >= gap_end && !after_gap_seen && first_after_gap != nullptr) {
            *first_after_gap = st;
            after_gap_seen = true;
          }
          // A consistent filter gates ~0.1% of good measurements at the 99.9% threshold.
          EXPECT_TRUE(st == FeatureEkfStatus::Ok || st == FeatureEkfStatus::Initialized ||
                      st == FeatureEkfStatus::RejectedOutlier);
          if (t > 1.0) {
            const Eigen::Vector3d e2 = sim.s() - ekf.position();
            nees.push_back(e2.dot(ekf.positionCovariance().llt().solve(e2)));
          }
        }
      }
    }
    // Noisy twist, white at the prediction rate (the model the filter assumes).
    const double tm = t + 0.5 * dt;
    Eigen::Vector3d v = CameraMotionSim::vc(tm), w = CameraMotionSim::wc(tm);
    for (int i = 0; i < 3; ++i) {
      v(i) += sv * n01(rng);
      w(i) += sw * n01(rng);
    }
    if (ekf.initialized()) ekf.predict(dt, v, w, Sigma_u);
    if (max_trace_growth_violation != nullptr && t >= gap_start && t < gap_end) {
      const double tr = ekf.positionCovariance().trace();
      if (last_trace > 0.0) {
        *max_trace_growth_violation = std::max(*max_trace_growth_violation, last_trace - tr);
      }
      last_trace = tr;
    }
    sim.step(dt);
  }
  return nees;
}

TEST(FeatureEkf, AverageNeesLiesInTheChiSquareBandOnSimulatedCameraMotion) {
  const int runs = 40;
  std::vector<std::vector<double>> all;
  std::vector<long> rejected_per_run, accepted_per_run;
  for (int r = 0; r < runs; ++r) {
    StaticFeatureEkf ekf;
    all.push_back(runNees(1000u + r, 8.0, 1e9, 1e9, Eigen::Vector3d::Zero(), ekf, nullptr));
    rejected_per_run.push_back(ekf.info().updates_rejected);
    accepted_per_run.push_back(ekf.info().updates_accepted);
  }
  const std::size_t K = all[0].size();
  ASSERT_GT(K, 150u);
  // Per-time average over runs (Bar-Shalom's ANEES) and its two-sided 95% band.
  const double lo = chi2Quantile(-1.959964, 3.0 * runs) / runs;
  const double hi = chi2Quantile(1.959964, 3.0 * runs) / runs;
  int inside = 0;
  double grand = 0.0;
  for (std::size_t k = 0; k < K; ++k) {
    double a = 0.0;
    for (int r = 0; r < runs; ++r) a += all[r][k];
    a /= runs;
    grand += a;
    inside += (a >= lo && a <= hi) ? 1 : 0;
  }
  grand /= static_cast<double>(K);
  long rejected = 0, accepted = 0;
  for (int r = 0; r < runs; ++r) {
    rejected += rejected_per_run[r];
    accepted += accepted_per_run[r];
  }
  const double reject_rate =
      static_cast<double>(rejected) / static_cast<double>(rejected + accepted);
  std::printf("[ EKF gate ] good measurements gated: %ld of %ld (%.3f%%, 0.1%% expected)\n",
              rejected, rejected + accepted, 100.0 * reject_rate);
  EXPECT_LT(reject_rate, 0.005);
  const double frac = static_cast<double>(inside) / static_cast<double>(K);
  std::printf(
      "[ EKF NEES ] %d runs x %zu updates: mean ANEES %.3f (dof 3), per-time 95%% band "
      "[%.3f, %.3f], fraction of times inside %.3f\n",
      runs, K, grand, lo, hi, frac);
  EXPECT_GT(grand, lo);
  EXPECT_LT(grand, hi);
  EXPECT_GT(frac, 0.90);
}

TEST(FeatureEkf, CoastsThroughAOneSecondGapAndRecovers) {
  const int runs = 20;
  std::vector<double> gap_all;
  double after_sum = 0.0;
  int after_n = 0;
  double worst_shrink = 0.0;
  for (int r = 0; r < runs; ++r) {
    StaticFeatureEkf ekf;
    std::vector<double> gap;
    FeatureEkfStatus first = FeatureEkfStatus::NotInitialized;
    const std::vector<double> nees = runNees(2000u + r, 6.0, 3.0, 4.0, Eigen::Vector3d::Zero(), ekf,
                                             &gap, &worst_shrink, &first);
    EXPECT_EQ(first, FeatureEkfStatus::Ok);             // re-acquired through the gate, no re-init
    EXPECT_EQ(ekf.trackState(), TrackState::Tracking);  // 1 s < lost_after = 1.5 s
    EXPECT_LT(ekf.info().updates_rejected, 3);          // the updates after the gap pass the gate
    gap_all.insert(gap_all.end(), gap.begin(), gap.end());
    // NEES over the 2 s after the gap (the last ~60 entries).
    for (std::size_t i = nees.size() - 55; i < nees.size(); ++i) {
      after_sum += nees[i];
      ++after_n;
    }
  }
  double gap_mean = 0.0;
  for (double g : gap_all) gap_mean += g;
  gap_mean /= static_cast<double>(gap_all.size());
  const double after_mean = after_sum / after_n;
  std::printf(
      "[ EKF gap  ] mean NEES during the 1 s gap %.3f (%zu samples), after it %.3f; "
      "largest drop of trace(P) during the gap %.3g\n",
      gap_mean, gap_all.size(), after_mean, worst_shrink);
  // The covariance is grown honestly while coasting: the error stays consistent with it.
  const double n = static_cast<double>(gap_all.size());
  EXPECT_GT(gap_mean, chi2Quantile(-2.575829, 3.0 * n) / n * 0.5);
  EXPECT_LT(gap_mean, chi2Quantile(2.575829, 3.0 * n) / n * 1.5);
  EXPECT_LE(worst_shrink, 1e-15);  // no update in the gap: trace(P) never decreases
  EXPECT_GT(after_mean, 2.0);
  EXPECT_LT(after_mean, 4.0);
}

TEST(FeatureEkf, GatingRejectsAGrossOutlierAndKeepsTheState) {
  StaticFeatureEkf ekf;
  const Eigen::Matrix3d R = 1e-4 * Eigen::Matrix3d::Identity();
  ASSERT_EQ(ekf.update(Eigen::Vector3d(0.1, 0.2, 2.0), R), FeatureEkfStatus::Initialized);
  ASSERT_EQ(ekf.predict(0.01, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Mat6::Zero()),
            FeatureEkfStatus::Ok);
  ASSERT_EQ(ekf.update(Eigen::Vector3d(0.105, 0.2, 2.01), R), FeatureEkfStatus::Ok);
  const Eigen::Vector3d x = ekf.position();
  const Eigen::Matrix3d P = ekf.positionCovariance();
  EXPECT_EQ(ekf.update(Eigen::Vector3d(0.6, 0.2, 2.0), R), FeatureEkfStatus::RejectedOutlier);
  EXPECT_GT(ekf.info().nis, pnmpc::kChi2Dof3P999);
  EXPECT_EQ(ekf.position(), x);
  EXPECT_EQ(ekf.positionCovariance(), P);
  EXPECT_EQ(ekf.info().consecutive_rejections, 1);
  // The next good measurement is accepted again.
  EXPECT_EQ(ekf.update(Eigen::Vector3d(0.1, 0.2, 2.0), R), FeatureEkfStatus::Ok);
  EXPECT_EQ(ekf.info().consecutive_rejections, 0);
}

TEST(FeatureEkf, PersistentDisagreementReinitialisesAfterTheConfiguredRejections) {
  FeatureEkfConfig cfg;
  cfg.max_consecutive_rejections = 3;
  StaticFeatureEkf ekf(cfg);
  const Eigen::Matrix3d R = 1e-4 * Eigen::Matrix3d::Identity();
  ekf.update(Eigen::Vector3d(0.1, 0.2, 2.0), R);
  const Eigen::Vector3d moved(0.9, 0.2, 2.0);  // e.g. a wrong data association earlier
  for (int i = 0; i < 3; ++i) EXPECT_EQ(ekf.update(moved, R), FeatureEkfStatus::RejectedOutlier);
  EXPECT_EQ(ekf.update(moved, R), FeatureEkfStatus::Initialized);
  EXPECT_EQ(ekf.position(), moved);
}

TEST(FeatureEkf, LostAfterTheConfiguredTimeAndReinitialisedByTheNextMeasurement) {
  FeatureEkfConfig cfg;
  cfg.lost_after = 0.5005;
  StaticFeatureEkf ekf(cfg);
  const Eigen::Matrix3d R = 1e-4 * Eigen::Matrix3d::Identity();
  const Mat6 Su = twistCovariance(0.05, 0.02);
  EXPECT_EQ(ekf.predict(0.002, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Su),
            FeatureEkfStatus::NotInitialized);
  ekf.update(Eigen::Vector3d(0.1, 0.2, 2.0), R);
  const Eigen::Vector3d v(0.2, 0.0, 0.0), w(0.0, 0.3, 0.0);
  int k = 0;
  double trace_prev = ekf.positionCovariance().trace();
  while (ekf.trackState() == TrackState::Tracking && k < 1000) {
    const FeatureEkfStatus st = ekf.predict(0.002, v, w, Su);
    ++k;
    EXPECT_GT(ekf.positionCovariance().trace(), trace_prev);  // grows while unseen
    trace_prev = ekf.positionCovariance().trace();
    if (k < 250) {
      EXPECT_EQ(st, FeatureEkfStatus::Ok) << k;
    }
  }
  EXPECT_EQ(k, 251);  // 251 * 2 ms is the first time beyond 0.5005 s
  EXPECT_EQ(ekf.trackState(), TrackState::Lost);
  EXPECT_EQ(ekf.predict(0.002, v, w, Su), FeatureEkfStatus::Lost);
  EXPECT_GT(ekf.positionCovariance().trace(), trace_prev);  // still propagated honestly
  const Eigen::Vector3d far(1.5, -0.5, 3.0);                // no gate while lost: re-acquired
  EXPECT_EQ(ekf.update(far, R), FeatureEkfStatus::Initialized);
  EXPECT_EQ(ekf.trackState(), TrackState::Tracking);
  EXPECT_EQ(ekf.position(), far);
}

TEST(FeatureEkf, NonFiniteAndInvalidInputsAreRejectedWithoutStateChange) {
  StaticFeatureEkf ekf;
  const Eigen::Matrix3d R = 1e-4 * Eigen::Matrix3d::Identity();
  ekf.update(Eigen::Vector3d(0.1, 0.2, 2.0), R);
  ekf.predict(0.002, Eigen::Vector3d(0.1, 0, 0), Eigen::Vector3d(0, 0.1, 0), Mat6::Identity());
  const Eigen::Vector3d x = ekf.position();
  const Eigen::Matrix3d P = ekf.positionCovariance();
  const double age = ekf.timeSinceUpdate();
  const double nan = std::nan("");
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  const Mat6 Su = Mat6::Identity();
  Mat6 Su_nan = Su;
  Su_nan(2, 4) = nan;
  EXPECT_EQ(ekf.predict(0.002, Eigen::Vector3d(nan, 0, 0), zero, Su),
            FeatureEkfStatus::RejectedNonFinite);
  EXPECT_EQ(ekf.predict(0.002, zero, Eigen::Vector3d(0, 0, nan), Su),
            FeatureEkfStatus::RejectedNonFinite);
  EXPECT_EQ(ekf.predict(0.002, zero, zero, Su_nan), FeatureEkfStatus::RejectedNonFinite);
  EXPECT_EQ(ekf.predict(nan, zero, zero, Su), FeatureEkfStatus::RejectedNonFinite);
  EXPECT_EQ(ekf.predict(0.0, zero, zero, Su), FeatureEkfStatus::RejectedInvalid);
  EXPECT_EQ(ekf.predict(-0.01, zero, zero, Su), FeatureEkfStatus::RejectedInvalid);
  Mat6 Su_bad = Su;
  Su_bad(1, 1) = -1.0;
  EXPECT_EQ(ekf.predict(0.002, zero, zero, Su_bad), FeatureEkfStatus::RejectedInvalid);
  Su_bad = Su;
  Su_bad(0, 3) = 0.5;  // not symmetric
  EXPECT_EQ(ekf.predict(0.002, zero, zero, Su_bad), FeatureEkfStatus::RejectedInvalid);
  EXPECT_EQ(ekf.update(Eigen::Vector3d(0.1, nan, 2.0), R), FeatureEkfStatus::RejectedNonFinite);
  Eigen::Matrix3d R_bad = R;
  R_bad(0, 0) = -1.0;
  EXPECT_EQ(ekf.update(Eigen::Vector3d(0.1, 0.2, 2.0), R_bad), FeatureEkfStatus::RejectedInvalid);
  R_bad = R;
  R_bad(0, 1) = 1.0;  // not symmetric
  EXPECT_EQ(ekf.update(Eigen::Vector3d(0.1, 0.2, 2.0), R_bad), FeatureEkfStatus::RejectedInvalid);
  EXPECT_EQ(ekf.position(), x);
  EXPECT_EQ(ekf.positionCovariance(), P);
  EXPECT_EQ(ekf.timeSinceUpdate(), age);
  EXPECT_TRUE(ekf.position().allFinite());
}

TEST(FeatureEkf, ConstantVelocityVariantTracksAMovingTargetTheStaticOneCannot) {
  // A target moving at 0.5 m/s in the world: the static model's NEES explodes, the
  // constant-velocity model stays consistent.
  const Eigen::Vector3d v_M(0.5, 0.0, 0.0);
  const int runs = 20;
  double nees_static = 0.0, nees_cv = 0.0;
  int n = 0;
  for (int r = 0; r < runs; ++r) {
    FeatureEkfConfig cfg;
    cfg.gate_nis = std::numeric_limits<double>::infinity();  // compare the models, not the gate
    StaticFeatureEkf a(cfg);
    MovingFeatureEkf b(cfg);
    const std::vector<double> na = runNees(3000u + r, 5.0, 1e9, 1e9, v_M, a, nullptr);
    const std::vector<double> nb = runNees(3000u + r, 5.0, 1e9, 1e9, v_M, b, nullptr);
    for (std::size_t i = 30; i < std::min(na.size(), nb.size()); ++i) {
      nees_static += na[i];
      nees_cv += nb[i];
      ++n;
    }
  }
  nees_static /= n;
  nees_cv /= n;
  std::printf(
      "[ EKF CV   ] target at 0.5 m/s: mean NEES static model %.2f, constant-velocity "
      "model %.2f\n",
      nees_static, nees_cv);
  EXPECT_GT(nees_static, 10.0);
  EXPECT_GT(nees_cv, 2.0);
  EXPECT_LT(nees_cv, 4.5);
}

TEST(FeatureEkf, PredictAndUpdateAllocateNothing) {
  if (!pnmpc::test::allocationCountingAvailable()) GTEST_SKIP() << "allocation counting off";
  StaticFeatureEkf a;
  MovingFeatureEkf b;
  const Eigen::Matrix3d R = 1e-4 * Eigen::Matrix3d::Identity();
  const Mat6 Su = twistCovariance(0.05, 0.02);
  const Eigen::Vector3d v(0.2, 0.0, 0.1), w(0.0, 0.3, 0.1);
  pnmpc::test::AllocationCounter counter;
  a.update(Eigen::Vector3d(0.1, 0.2, 2.0), R);
  b.update(Eigen::Vector3d(0.1, 0.2, 2.0), R);
  for (int k = 0; k < 1000; ++k) {
    a.predict(0.002, v, w, Su);
    b.predict(0.002, v, w, Su);
    if (k % 17 == 0) {
      a.update(a.position() + Eigen::Vector3d(1e-3, 0, 0), R);
      b.update(b.position() + Eigen::Vector3d(1e-3, 0, 0), R);
    }
  }
  EXPECT_EQ(counter.count(), 0);
  EXPECT_GT(a.info().updates_accepted, 50);
  // The counter does count: a heap allocation is seen.
  pnmpc::test::AllocationCounter probe;
  std::vector<double>* heap = new std::vector<double>(100, 1.0);
  EXPECT_GE(probe.count(), 2);
  delete heap;
}

TEST(FeatureEkf, BadConfigurationThrowsNamingTheField) {
  const auto message = [](FeatureEkfConfig c) -> std::string {
    try {
      StaticFeatureEkf ekf(c);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  FeatureEkfConfig c;
  c.lost_after = 0.0;
  EXPECT_NE(message(c).find("lost_after"), std::string::npos);
  c = {};
  c.gate_nis = -1.0;
  EXPECT_NE(message(c).find("gate_nis"), std::string::npos);
  c = {};
  c.max_consecutive_rejections = 0;
  EXPECT_NE(message(c).find("max_consecutive_rejections"), std::string::npos);
  c = {};
  c.position_noise_density = std::nan("");
  EXPECT_NE(message(c).find("position_noise_density"), std::string::npos);
}

}  // namespace
