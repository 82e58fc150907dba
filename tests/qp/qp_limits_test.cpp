// Iteration cap, time budget and invalid input.
#include <gtest/gtest.h>

#include <random>

#include "pnmpc/core/qp/active_set.hpp"
#include "qp/qp_test_util.hpp"

namespace pnmpc::qp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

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
