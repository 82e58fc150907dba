// Summary metrics on a synthetic log with known answers.
#include <gtest/gtest.h>

#include <cmath>

#include "pnmpc/sim/metrics.hpp"
#include "pnmpc/sim/sim_log.hpp"

namespace pnmpc::sim {
namespace {

TEST(Metrics, KnownAnswersOnASyntheticLog) {
  MetricsAccumulator acc(2);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k < 100; ++k) {
    StepRecord r;
    r.position_error = (k % 2 == 0) ? 3.0 : 4.0;  // rmse = sqrt((9 + 16) / 2)
    r.solve_time_us = k + 1;                      // 1 .. 100
    r.failure = k == 10 || k == 20;
    r.softened = k == 30;
    r.recovering = k >= 40 && k < 43;
    PairRecord a, b;
    a.fov_violation = (k - 50) / 100.0;  // max 0.49, visible for k <= 50
    a.reproj_paper = 1.0;
    a.reproj_isotropic = (k % 2 == 0) ? 1.0 : 3.0;  // mean 2, std 1
    a.reproj_marginal = nan;                        // never evaluated
    b.fov_violation = -0.1;
    b.reproj_paper = k < 50 ? 2.0 : nan;
    r.pairs = {a, b};
    acc.add(r);
  }
  const Summary s = acc.summary(0.25, 1.5, 3, 4);
  EXPECT_EQ(s.steps, 100);
  EXPECT_NEAR(s.position_rmse, std::sqrt(12.5), 1e-12);
  EXPECT_DOUBLE_EQ(s.solve_time_us.p50, 50.0);
  EXPECT_DOUBLE_EQ(s.solve_time_us.p95, 95.0);
  EXPECT_DOUBLE_EQ(s.solve_time_us.p99, 99.0);
  EXPECT_DOUBLE_EQ(s.solve_time_us.max, 100.0);
  EXPECT_EQ(s.qp_failures, 2);
  EXPECT_EQ(s.softened_steps, 1);
  EXPECT_EQ(s.recovery_steps, 3);
  EXPECT_DOUBLE_EQ(s.thrust_bound_violation, 0.25);
  EXPECT_DOUBLE_EQ(s.rate_bound_violation, 1.5);
  EXPECT_NEAR(s.fov_max_violation, 0.49, 1e-12);
  ASSERT_EQ(s.pairs.size(), 2u);
  EXPECT_NEAR(s.pairs[0].visible_fraction, 0.51, 1e-12);
  EXPECT_NEAR(s.pairs[1].visible_fraction, 1.0, 1e-12);
  EXPECT_NEAR(s.visible_fraction, 0.755, 1e-12);
  EXPECT_NEAR(s.pairs[0].reproj_isotropic.mean, 2.0, 1e-12);
  EXPECT_NEAR(s.pairs[0].reproj_isotropic.std, 1.0, 1e-12);
  EXPECT_EQ(s.pairs[0].reproj_marginal.count, 0);
  EXPECT_TRUE(std::isnan(s.pairs[0].reproj_marginal.mean));
  EXPECT_EQ(s.pairs[1].reproj_paper.count, 50);
  EXPECT_NEAR(s.pairs[1].reproj_paper.mean, 2.0, 1e-12);

  const nlohmann::json j = summaryJson(s);
  for (const char* key :
       {"fov_max_violation", "visible_fraction", "thrust_bound_violation", "rate_bound_violation",
        "position_rmse", "solve_time_us", "qp_failures", "steps", "features"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_DOUBLE_EQ(j["solve_time_us"]["p95"].get<double>(), 95.0);
  EXPECT_TRUE(j["features"][0]["reprojection_error_px"]["full_marginal"]["mean"].is_null());
  EXPECT_DOUBLE_EQ(j["features"][0]["reprojection_error_px"]["isotropic"]["std"].get<double>(),
                   1.0);
}

TEST(Metrics, StepKindsAreCountedAndTimedApart) {
  // 100 steps: k % 4 picks the kind; kind i's steps take 10^i * (k + 1) us.
  MetricsAccumulator acc(0);
  for (int k = 0; k < 100; ++k) {
    StepRecord r;
    const int i = k % kNumStepKinds;
    r.kind = kindAt(i);
    r.solve_time_us = std::pow(10.0, i) * (k + 1);
    r.decline = k % 8 == 0 ? RiccatiDecline::LastStep : RiccatiDecline::MaxRows;
    acc.add(r);
  }
  StepRecord none;  // a step without a kind (a baseline's) is in no kind's count
  none.solve_time_us = 1e9;
  acc.add(none);
  const Summary s = acc.summary(0, 0, 0, 0);
  ASSERT_EQ(s.kinds.size(), std::size_t(kNumStepKinds));
  for (int i = 0; i < kNumStepKinds; ++i) {
    const KindSummary& ks = s.kinds[std::size_t(i)];
    EXPECT_EQ(ks.steps, 25) << toString(kindAt(i));
    // Kind i's steps are k = i, i + 4, ..., i + 96: nearest-rank p50 is the 13th, k = i + 48.
    const double scale = std::pow(10.0, i);
    EXPECT_DOUBLE_EQ(ks.solve_time_us.p50, scale * (i + 49)) << toString(kindAt(i));
    EXPECT_DOUBLE_EQ(ks.solve_time_us.max, scale * (i + 97)) << toString(kindAt(i));
  }
  EXPECT_DOUBLE_EQ(s.solve_time_us.max, 1e9);
  // Declines are counted on the qp steps only (k % 4 == 0): half of them k % 8 == 0.
  ASSERT_EQ(s.declines.size(), std::size_t(kNumRiccatiDeclines));
  EXPECT_EQ(s.declines[std::size_t(RiccatiDecline::LastStep)], 13);
  EXPECT_EQ(s.declines[std::size_t(RiccatiDecline::MaxRows)], 12);
  EXPECT_EQ(s.declines[std::size_t(RiccatiDecline::Pivot)], 0);
  const nlohmann::json j = summaryJson(s);
  ASSERT_TRUE(j.contains("step_kinds"));
  EXPECT_EQ(j["step_kinds"]["held"]["steps"].get<long>(), 25);
  EXPECT_DOUBLE_EQ(j["step_kinds"]["fallback"]["solve_time_us"]["max"].get<double>(), 1000.0 * 100);
  EXPECT_EQ(j["riccati_declines"]["max_rows"].get<long>(), 12);
  EXPECT_FALSE(j["riccati_declines"].contains("none"));

  MetricsAccumulator baseline(0);
  baseline.add(none);
  EXPECT_TRUE(baseline.summary(0, 0, 0, 0).kinds.empty());
  EXPECT_FALSE(summaryJson(baseline.summary(0, 0, 0, 0)).contains("step_kinds"));
}

TEST(Metrics, FeatureBehindTheCameraIsAnInfiniteViolation) {
  MetricsAccumulator acc(1);
  StepRecord r;
  r.pairs.resize(1);  // default: +inf violation
  acc.add(r);
  const Summary s = acc.summary(0, 0, 0, 0);
  EXPECT_TRUE(std::isinf(s.fov_max_violation));
  EXPECT_DOUBLE_EQ(s.visible_fraction, 0.0);
  EXPECT_TRUE(summaryJson(s)["fov_max_violation"].is_null());
}

TEST(Metrics, PercentileIsNearestRank) {
  std::vector<double> v = {5, 1, 4, 2, 3};
  EXPECT_DOUBLE_EQ(percentile(v, 0.5), 3.0);
  EXPECT_DOUBLE_EQ(percentile(v, 1.0), 5.0);
  EXPECT_DOUBLE_EQ(percentile(v, 0.0), 1.0);
  std::vector<double> e;
  EXPECT_DOUBLE_EQ(percentile(e, 0.5), 0.0);
}

}  // namespace
}  // namespace pnmpc::sim
