// Degenerate and equality-constrained problems: duplicate and linearly dependent rows, redundant
// bounds, zero rows, ties, fixed variables, pure equality QPs (against a direct KKT solve).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "pnmpc/core/qp/active_set.hpp"
#include "qp/qp_test_util.hpp"

namespace pnmpc::qp {
namespace {

using test::kInf;

// Solve q, expect Optimal, an independent KKT certificate and (if given) the known solution.
void expectSolved(const test::RandomQp& q, const char* what, bool check_z = true) {
  ActiveSetQp<> s(int(q.H.rows()), int(q.A.rows()));
  const QpStatus st = s.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA);
  ASSERT_EQ(st, QpStatus::Optimal) << what;
  EXPECT_LT(test::independentKkt(q, s), 1e-8) << what;
  EXPECT_LT(s.info().maxResidual(), 1e-8) << what;
  if (check_z) {
    EXPECT_LT((s.primal() - q.z).lpNorm<Eigen::Infinity>(), 1e-7) << what;
  }
}

TEST(QpDegenerate, DuplicateActiveRowsAreSolved) {
  std::mt19937 rng(11);
  for (int t = 0; t < 200; ++t) {
    test::RandomQp q = test::makeRandomQp(rng, 12, 10, 0.8, false);
    // Append copies (and scaled copies) of every row: the active ones become degenerate.
    const int m = int(q.A.rows());
    test::RandomQp d = q;
    d.A.conservativeResize(3 * m, Eigen::NoChange);
    d.lbA.conservativeResize(3 * m);
    d.ubA.conservativeResize(3 * m);
    for (int i = 0; i < m; ++i) {
      d.A.row(m + i) = q.A.row(i);
      d.lbA(m + i) = q.lbA(i);
      d.ubA(m + i) = q.ubA(i);
      d.A.row(2 * m + i) = -2.5 * q.A.row(i);  // the same constraint, sides swapped
      d.lbA(2 * m + i) = -2.5 * q.ubA(i);
      d.ubA(2 * m + i) = -2.5 * q.lbA(i);
    }
    expectSolved(d, "duplicated rows");
  }
}

TEST(QpDegenerate, LinearlyDependentRowsAreSolved) {
  std::mt19937 rng(12);
  for (int t = 0; t < 200; ++t) {
    test::RandomQp q = test::makeRandomQp(rng, 15, 8, 0.9, false);
    // Add rows that are sums of two active rows, with the implied (tight) bounds where finite.
    const int m = int(q.A.rows());
    const Eigen::VectorXd Az = q.A * q.z;
    test::RandomQp d = q;
    int added = 0;
    for (int i = 0; i + 1 < m; ++i) {
      d.A.conservativeResize(m + added + 1, Eigen::NoChange);
      d.lbA.conservativeResize(m + added + 1);
      d.ubA.conservativeResize(m + added + 1);
      d.A.row(m + added) = q.A.row(i) + q.A.row(i + 1);
      d.lbA(m + added) = std::isfinite(q.lbA(i) + q.lbA(i + 1)) ? q.lbA(i) + q.lbA(i + 1) : -kInf;
      d.ubA(m + added) = std::isfinite(q.ubA(i) + q.ubA(i + 1)) ? q.ubA(i) + q.ubA(i + 1) : kInf;
      ++added;
    }
    expectSolved(d, "dependent rows");
  }
}

TEST(QpDegenerate, RedundantBoundsAsRowsAreSolved) {
  std::mt19937 rng(13);
  for (int t = 0; t < 200; ++t) {
    test::RandomQp q = test::makeRandomQp(rng, 10, 5, 0.9, false);
    const int n = int(q.H.rows()), m = int(q.A.rows());
    test::RandomQp d = q;
    d.A.conservativeResize(m + n, Eigen::NoChange);
    d.lbA.conservativeResize(m + n);
    d.ubA.conservativeResize(m + n);
    d.A.bottomRows(n) = Eigen::MatrixXd::Identity(n, n);  // the bounds again, as rows
    d.lbA.tail(n) = q.lb;
    d.ubA.tail(n) = q.ub;
    expectSolved(d, "bounds repeated as rows");
  }
}

TEST(QpDegenerate, ZeroRowsAreIgnoredWhenTriviallySatisfied) {
  std::mt19937 rng(14);
  for (int t = 0; t < 100; ++t) {
    test::RandomQp q = test::makeRandomQp(rng, 8, 6, 0.6, false);
    const int m = int(q.A.rows());
    test::RandomQp d = q;
    d.A.conservativeResize(m + 3, Eigen::NoChange);
    d.lbA.conservativeResize(m + 3);
    d.ubA.conservativeResize(m + 3);
    d.A.bottomRows(3).setZero();
    d.lbA.tail(3) << 0.0, -1.0, -kInf;  // 0 = 0, -1 <= 0, 0 <= 0
    d.ubA.tail(3) << 0.0, kInf, 0.0;
    expectSolved(d, "zero rows");
  }
}

TEST(QpDegenerate, TiesInTheRatioTestAreSolved) {
  // A symmetric problem: min 1/2|z|^2 - 1'z subject to sums of pairs <= 1 and z <= 0.4; many
  // constraints become active at the same step with equal multipliers.
  for (int n : {4, 8, 16}) {
    test::RandomQp q;
    q.H = Eigen::MatrixXd::Identity(n, n);
    q.h = -Eigen::VectorXd::Ones(n);
    q.lb = Eigen::VectorXd::Constant(n, -kInf);
    q.ub = Eigen::VectorXd::Constant(n, 0.4);
    q.A = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i < n; ++i) {
      q.A(i, i) = 1;
      q.A(i, (i + 1) % n) = 1;
    }
    q.lbA = Eigen::VectorXd::Constant(n, -kInf);
    q.ubA = Eigen::VectorXd::Constant(n, 0.8);  // = 0.4 + 0.4: every row active with the bounds
    q.z = Eigen::VectorXd::Constant(n, 0.4);
    expectSolved(q, "ties");
  }
}

TEST(QpDegenerate, FixedVariablesAndEqualityRowsMatchADirectKktSolve) {
  std::mt19937 rng(15);
  std::normal_distribution<double> N01;
  for (int t = 0; t < 200; ++t) {
    const int n = 3 + t % 20, me = 1 + t % (n - 1), nf = t % 2;
    Eigen::MatrixXd M = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return N01(rng); });
    Eigen::MatrixXd H = M * M.transpose() + Eigen::MatrixXd::Identity(n, n);
    Eigen::VectorXd h = Eigen::VectorXd::NullaryExpr(n, [&] { return N01(rng); });
    Eigen::MatrixXd A = Eigen::MatrixXd::NullaryExpr(me, n, [&] { return N01(rng); });
    Eigen::VectorXd b = Eigen::VectorXd::NullaryExpr(me, [&] { return N01(rng); });
    Eigen::VectorXd lb = Eigen::VectorXd::Constant(n, -kInf), ub = -lb;
    if (nf) lb(n - 1) = ub(n - 1) = 0.3;  // a fixed variable
    // Direct KKT solve with the fixed variable as one more equality.
    const int mt = me + nf;
    Eigen::MatrixXd C(mt, n);
    Eigen::VectorXd d(mt);
    C.topRows(me) = A;
    d.head(me) = b;
    if (nf) {
      C.row(me).setZero();
      C(me, n - 1) = 1;
      d(me) = 0.3;
    }
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + mt, n + mt);
    K.topLeftCorner(n, n) = H;
    K.topRightCorner(n, mt) = C.transpose();
    K.bottomLeftCorner(mt, n) = C;
    Eigen::VectorXd rhs(n + mt);
    rhs << -h, d;
    const Eigen::VectorXd sol = K.fullPivLu().solve(rhs);
    ActiveSetQp<> s(n, me);
    ASSERT_EQ(s.solve(H, h, A, lb, ub, b, b), QpStatus::Optimal);
    EXPECT_LT((s.primal() - sol.head(n)).lpNorm<Eigen::Infinity>(), 1e-8 * (1 + sol.norm()));
    // Equality multipliers: H z + h = A' yc + yb, so yc = -lambda of the KKT system above.
    EXPECT_LT((s.dualRows() + sol.segment(n, me)).lpNorm<Eigen::Infinity>(),
              1e-7 * (1 + sol.norm()));
    for (int i = 0; i < me; ++i) EXPECT_EQ(s.workingSet()(n + i), 2);
  }
}

TEST(QpDegenerate, DependentConsistentEqualitiesAreSolved) {
  // Equalities repeated and combined (consistent): the duplicates are dropped, not infeasible.
  std::mt19937 rng(16);
  std::normal_distribution<double> N01;
  for (int t = 0; t < 100; ++t) {
    const int n = 6;
    Eigen::MatrixXd H = Eigen::MatrixXd::Identity(n, n);
    Eigen::VectorXd h = Eigen::VectorXd::NullaryExpr(n, [&] { return N01(rng); });
    Eigen::MatrixXd A(4, n);
    A.row(0) = Eigen::RowVectorXd::NullaryExpr(n, [&] { return N01(rng); });
    A.row(1) = Eigen::RowVectorXd::NullaryExpr(n, [&] { return N01(rng); });
    A.row(2) = A.row(0) - 3 * A.row(1);
    A.row(3) = A.row(1);
    Eigen::VectorXd b(4);
    b << 1.0, -2.0, 7.0, -2.0;
    Eigen::VectorXd lb = Eigen::VectorXd::Constant(n, -kInf), ub = -lb;
    ActiveSetQp<> s(n, 4);
    ASSERT_EQ(s.solve(H, h, A, lb, ub, b, b), QpStatus::Optimal);
    EXPECT_LT((A * s.primal() - b).lpNorm<Eigen::Infinity>(), 1e-9);
    EXPECT_LT(s.info().maxResidual(), 1e-9);
  }
}

}  // namespace
}  // namespace pnmpc::qp
