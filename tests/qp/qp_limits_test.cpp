// Iteration cap, time budget and invalid input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "pnmpc/core/qp/active_set.hpp"
#include "qp/qp_test_util.hpp"

namespace pnmpc::qp {
namespace {

using test::kInf;

TEST(QpLimits, IterationCapReturnsIterationLimitNeverOptimal) {
  std::mt19937 rng(41);
  for (int t = 0; t < 50; ++t) {
    test::RandomQp q = test::makeRandomQp(rng, 40, 100, 0.9);
    QpSettings settings;
    ActiveSetQp<> full(40, 100, settings);
    ASSERT_EQ(full.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA), QpStatus::Optimal);
    const int needed = full.info().iterations;
    ASSERT_GT(needed, 3);
    settings.max_iterations = needed / 2;
    ActiveSetQp<> capped(40, 100, settings);
    EXPECT_EQ(capped.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA), QpStatus::IterationLimit);
    EXPECT_LE(capped.info().iterations, settings.max_iterations);
    EXPECT_EQ(capped.info().status, QpStatus::IterationLimit);
    EXPECT_TRUE(capped.primal().allFinite());
    // The returned point is the last dual iterate; its infeasibility is reported.
    EXPECT_GT(capped.info().primal_feasibility, 0.0);
  }
}

TEST(QpLimits, TimeBudgetStopsALongSolve) {
  std::mt19937 rng(42);
  test::RandomQp q = test::makeRandomQp(rng, 120, 320, 0.95);
  QpSettings settings;
  ActiveSetQp<> full(120, 320, settings);
  ASSERT_EQ(full.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA), QpStatus::Optimal);
  settings.time_budget_us = 1.0;  // far below what the solve needs
  ActiveSetQp<> budget(120, 320, settings);
  EXPECT_EQ(budget.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA), QpStatus::IterationLimit);
  EXPECT_LT(budget.info().iterations, full.info().iterations);
  EXPECT_LE(budget.info().iterations, 8);  // the clock is read every 4 iterations
}

// ---- hard cases: many working-set changes (issue 8) ----------------------------------------

// Degenerate: the n - 1 constraints of makeRandomQp with multipliers, and every other bound and
// row made weakly active at z* (a bound through z*, zero multiplier). A cold solve adds about
// one constraint per variable.
test::RandomQp makeDegenerateQp(std::mt19937& rng, int n, int m) {
  test::RandomQp q = test::makeRandomQp(rng, n, m, 1.0, false);
  const Eigen::VectorXd Az = q.A * q.z;
  for (int i = 0; i < m; ++i) {
    if (q.lbA(i) < Az(i) && q.ubA(i) > Az(i)) (i % 2 ? q.lbA(i) : q.ubA(i)) = Az(i);
  }
  for (int j = 0; j < n; ++j) {
    if (q.lb(j) < q.z(j) && q.ub(j) > q.z(j)) (j % 2 ? q.lb(j) : q.ub(j)) = q.z(j);
  }
  return q;
}

// Add-and-drop: n / 4 upper rows active at z* with large multipliers, so that the unconstrained
// minimiser z_u lies far from z*; the other rows are decoys, normals close to z_u - z* and bounds
// 0-0.6 above a'z*. The decoys are the most violated at z_u and enter first; the true rows push
// their multipliers to zero and the dual method drops them again.
test::RandomQp makeAddDropQp(std::mt19937& rng, int n, int m) {
  std::normal_distribution<double> N01(0.0, 1.0);
  std::uniform_real_distribution<double> U01(0.0, 1.0);
  const int na = n / 4;
  test::RandomQp q;
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) M(i, j) = N01(rng);
  q.H = M * M.transpose() / n;
  q.H.diagonal().array() += 0.1;
  q.z.resize(n);
  for (int j = 0; j < n; ++j) q.z(j) = N01(rng);
  q.lb = Eigen::VectorXd::Constant(n, -kInf);
  q.ub = Eigen::VectorXd::Constant(n, kInf);
  q.A.resize(m, n);
  for (int i = 0; i < na; ++i) {
    for (int j = 0; j < n; ++j) q.A(i, j) = N01(rng);
    q.A.row(i).normalize();
  }
  Eigen::VectorXd yc(na);
  for (int i = 0; i < na; ++i) yc(i) = -(5.0 + 10.0 * U01(rng));
  q.h = -q.H * q.z + q.A.topRows(na).transpose() * yc;
  const Eigen::VectorXd zu = q.H.ldlt().solve(-q.h);
  const Eigen::VectorXd dir = (zu - q.z).normalized();
  for (int i = na; i < m; ++i) {
    for (int j = 0; j < n; ++j) q.A(i, j) = dir(j) + 2.0 * N01(rng) / std::sqrt(double(n));
    q.A.row(i).normalize();
  }
  const Eigen::VectorXd Az = q.A * q.z;
  q.lbA = Eigen::VectorXd::Constant(m, -kInf);
  q.ubA.resize(m);
  for (int i = 0; i < m; ++i) q.ubA(i) = i < na ? Az(i) : Az(i) + 0.6 * U01(rng);
  return q;
}

struct HardQp {
  const char* family;
  test::RandomQp q;
};

// Sizes 20 x 60 to 120 x 320, both families.
std::vector<HardQp> hardQps() {
  std::mt19937 rng(8);
  std::vector<HardQp> qps;
  for (int n = 20; n <= 120; n += 20) {
    const int m = std::min(320, 3 * n);
    qps.push_back({"degenerate", makeDegenerateQp(rng, n, m)});
    qps.push_back({"add-drop", makeAddDropQp(rng, n, m)});
  }
  return qps;
}

// The cap k holds on every solve: at most k working-set changes, IterationLimit exactly when the
// uncapped solve needed more than k, a finite primal, and info().status the returned status.
void expectCapHolds(ActiveSetQp<>& capped, QpStatus st, int k, int needed,
                    const std::string& what) {
  SCOPED_TRACE(what + ", cap " + std::to_string(k) + ", needed " + std::to_string(needed));
  EXPECT_LE(capped.info().iterations, k);
  EXPECT_EQ(capped.info().status, st);
  EXPECT_TRUE(capped.primal().allFinite());
  if (needed > k) {
    EXPECT_EQ(st, QpStatus::IterationLimit);
  } else {
    EXPECT_EQ(st, QpStatus::Optimal);
    EXPECT_EQ(capped.info().iterations, needed);
  }
}

TEST(QpLimits, HardCasesNeedManyWorkingSetChanges) {
  for (const HardQp& c : hardQps()) {
    const test::RandomQp& q = c.q;
    const int n = int(q.H.rows()), m = int(q.A.rows());
    SCOPED_TRACE(std::string(c.family) + " " + std::to_string(n) + " x " + std::to_string(m));
    ActiveSetQp<> full(n, m);
    ASSERT_EQ(full.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA), QpStatus::Optimal);
    EXPECT_LT((full.primal() - q.z).lpNorm<Eigen::Infinity>(), 1e-8);
    EXPECT_LT(test::independentKkt(q, full), 1e-6);
    if (std::string(c.family) == "degenerate") {
      EXPECT_GE(full.info().iterations, n - 1);
    } else {  // adds - drops = working-set size, so (iterations - size) / 2 drops
      EXPECT_GE(full.info().iterations - full.info().working_set_size, 2 * (n / 20));
    }
  }
}

TEST(QpLimits, IterationCapHoldsOnColdSolvesOfHardCases) {
  for (const HardQp& c : hardQps()) {
    const test::RandomQp& q = c.q;
    const int n = int(q.H.rows()), m = int(q.A.rows());
    ActiveSetQp<> full(n, m);
    ASSERT_EQ(full.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA), QpStatus::Optimal);
    const int needed = full.info().iterations;
    for (int k : {1, 2, 5, 10, 50}) {
      QpSettings settings;
      settings.max_iterations = k;
      ActiveSetQp<> capped(n, m, settings);
      const QpStatus st = capped.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA);
      expectCapHolds(capped, st, k, needed, std::string(c.family) + " " + std::to_string(n));
    }
  }
}

// Warm starts from the working set of another QP of the same family: the solver first drops
// the entries whose multipliers are negative, and those drops count against the cap too.
TEST(QpLimits, IterationCapHoldsOnWarmStartsFromAWrongWorkingSet) {
  const std::vector<HardQp> qps = hardQps();
  std::mt19937 rng(9);
  for (std::size_t i = 0; i + 2 < qps.size(); ++i) {
    const test::RandomQp& q = qps[i].q;
    const test::RandomQp& other = qps[i + 2].q;  // same family, the next size up
    const int n = int(q.H.rows()), m = int(q.A.rows());
    ActiveSetQp<> donor(int(other.H.rows()), int(other.A.rows()));
    ASSERT_EQ(donor.solve(other.H, other.h, other.A, other.lb, other.ub, other.lbA, other.ubA),
              QpStatus::Optimal);
    ActiveSetQp<>::WorkingSet wrong = donor.workingSet().head(n + m);
    std::shuffle(wrong.data(), wrong.data() + wrong.size(), rng);
    ActiveSetQp<> full(n, m);
    full.setWorkingSet(wrong);
    ASSERT_EQ(full.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA), QpStatus::Optimal);
    EXPECT_LT((full.primal() - q.z).lpNorm<Eigen::Infinity>(), 1e-8);
    const int needed = full.info().iterations;
    for (int k : {1, 2, 5, 10, 50}) {
      QpSettings settings;
      settings.max_iterations = k;
      ActiveSetQp<> capped(n, m, settings);
      capped.setWorkingSet(wrong);
      const QpStatus st = capped.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA);
      expectCapHolds(capped, st, k, needed,
                     std::string(qps[i].family) + " warm " + std::to_string(n));
    }
  }
}

// A time budget stops the hard solves early. No wall-clock threshold is asserted (the machine
// is shared): the budget of 1 µs is far below any of these solves, and the clock is read every
// 4 iterations, so the solve stops at iteration 4 or 8 whatever the load.
TEST(QpLimits, TimeBudgetStopsHardCasesBeforeTheirEnd) {
  for (const HardQp& c : hardQps()) {
    const test::RandomQp& q = c.q;
    const int n = int(q.H.rows()), m = int(q.A.rows());
    SCOPED_TRACE(std::string(c.family) + " " + std::to_string(n));
    ActiveSetQp<> full(n, m);
    ASSERT_EQ(full.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA), QpStatus::Optimal);
    if (full.info().iterations <= 8) continue;
    QpSettings settings;
    settings.time_budget_us = 1.0;
    ActiveSetQp<> budget(n, m, settings);
    const QpStatus st = budget.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA);
    EXPECT_EQ(st, QpStatus::IterationLimit);
    EXPECT_EQ(budget.info().status, st);
    EXPECT_LT(budget.info().iterations, full.info().iterations);
    EXPECT_LE(budget.info().iterations, 8);
    EXPECT_TRUE(budget.primal().allFinite());
  }
}

TEST(QpLimits, InvalidInputIsReported) {
  std::mt19937 rng(43);
  test::RandomQp q = test::makeRandomQp(rng, 5, 4);
  ActiveSetQp<> s(5, 4);
  auto solveWith = [&](const test::RandomQp& d) {
    return s.solve(d.H, d.h, d.A, d.lb, d.ub, d.lbA, d.ubA);
  };
  test::RandomQp d = q;
  d.H(1, 0) = NAN;
  EXPECT_EQ(solveWith(d), QpStatus::InvalidInput);
  d = q;
  d.A(2, 3) = kInf;
  EXPECT_EQ(solveWith(d), QpStatus::InvalidInput);
  d = q;
  d.h(0) = NAN;
  EXPECT_EQ(solveWith(d), QpStatus::InvalidInput);
  d = q;
  d.lb(2) = 1;
  d.ub(2) = 0;
  EXPECT_EQ(solveWith(d), QpStatus::InvalidInput);
  d = q;
  d.lbA(1) = 2;
  d.ubA(1) = 1;
  EXPECT_EQ(solveWith(d), QpStatus::InvalidInput);
  d = q;
  d.lbA(0) = NAN;
  EXPECT_EQ(solveWith(d), QpStatus::InvalidInput);
  d = q;
  d.lb(0) = kInf;
  d.ub(0) = kInf;
  EXPECT_EQ(solveWith(d), QpStatus::InvalidInput);
  // Wrong sizes.
  EXPECT_EQ(s.solve(q.H, q.h, q.A.topRows(3), q.lb, q.ub, q.lbA.head(3), q.ubA.head(3)),
            QpStatus::InvalidInput);
  // Hot start before any solve.
  ActiveSetQp<> fresh(5, 4);
  EXPECT_EQ(fresh.solveHot(q.h, q.lb, q.ub, q.lbA, q.ubA), QpStatus::InvalidInput);
  // And a valid problem still solves afterwards.
  EXPECT_EQ(solveWith(q), QpStatus::Optimal);
}

TEST(QpLimits, IndefiniteHessianIsANumericalFailure) {
  Eigen::MatrixXd H(2, 2);
  H << 1, 0, 0, -1;
  Eigen::VectorXd h = Eigen::VectorXd::Zero(2), lb = -Eigen::VectorXd::Ones(2), ub = -lb;
  Eigen::MatrixXd A(0, 2);
  Eigen::VectorXd e(0);
  ActiveSetQp<> s(2, 0);
  EXPECT_EQ(s.solve(H, h, A, lb, ub, e, e), QpStatus::NumericalFailure);
}

TEST(QpLimits, SemidefiniteHessianUsesProximalIterations) {
  // An LP in a box (H = 0): min -x - 2y, x + y <= 1, 0 <= x, y <= 1 -> (0, 1).
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(2, 2);
  Eigen::VectorXd h(2), lb = Eigen::VectorXd::Zero(2), ub = Eigen::VectorXd::Ones(2);
  h << -1, -2;
  Eigen::MatrixXd A = Eigen::MatrixXd::Ones(1, 2);
  Eigen::VectorXd lbA(1), ubA(1);
  lbA << -kInf;
  ubA << 1;
  ActiveSetQp<> s(2, 1);
  ASSERT_EQ(s.solve(H, h, A, lb, ub, lbA, ubA), QpStatus::Optimal);
  EXPECT_NEAR(s.primal()(0), 0.0, 1e-9);
  EXPECT_NEAR(s.primal()(1), 1.0, 1e-9);
  EXPECT_NEAR(s.info().objective, -2.0, 1e-9);
  EXPECT_GT(s.info().regularisation, 0.0);
  EXPECT_GE(s.info().proximal_iterations, 1);
}

}  // namespace
}  // namespace pnmpc::qp

namespace pnmpc::qp {
namespace {

TEST(QpSizes, FixedSizeWithoutRowsSolvesABoxQp) {
  // min 1/2 |z|^2 - (2, -2, 0.5, 0)'z in the box [-1, 1]^4 -> (1, -1, 0.5, 0).
  ActiveSetQp<4, 0> s;
  const Eigen::Matrix<double, 4, 4> H = Eigen::Matrix<double, 4, 4>::Identity();
  Eigen::Matrix<double, 4, 1> h(-2, 2, -0.5, 0), lb = -Eigen::Matrix<double, 4, 1>::Ones(),
                                                 ub = Eigen::Matrix<double, 4, 1>::Ones(),
                                                 expected(1, -1, 0.5, 0);
  const Eigen::Matrix<double, 0, 4> A;
  const Eigen::Matrix<double, 0, 1> none;
  ASSERT_EQ(s.solve(H, h, A, lb, ub, none, none), QpStatus::Optimal);
  EXPECT_LT((s.primal() - expected).lpNorm<Eigen::Infinity>(), 1e-12);
  EXPECT_EQ(s.info().working_set_size, 2);
  EXPECT_EQ(s.workingSet()(0), 1);
  EXPECT_EQ(s.workingSet()(1), -1);
  EXPECT_NEAR(s.dualBounds()(0), -1.0, 1e-12);  // upper bound active: y < 0
  EXPECT_NEAR(s.dualBounds()(1), 1.0, 1e-12);
}

}  // namespace
}  // namespace pnmpc::qp
