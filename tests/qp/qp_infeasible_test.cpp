// Infeasible problems are reported Infeasible (proven by the dual), never Optimal.
#include <gtest/gtest.h>

#include <random>

#include "pnmpc/core/qp/active_set.hpp"
#include "qp/qp_test_util.hpp"

namespace pnmpc::qp {
namespace {

using test::kInf;

TEST(QpInfeasible, ContradictoryRowsAreInfeasible) {
  // x + y >= 2 and x + y <= 1 (as two rows), and the same through a scaled copy.
  Eigen::MatrixXd H = Eigen::MatrixXd::Identity(2, 2);
  Eigen::VectorXd h = Eigen::VectorXd::Zero(2);
  Eigen::MatrixXd A(2, 2);
  A << 1, 1, -3, -3;
  Eigen::VectorXd lbA(2), ubA(2), lb(2), ub(2);
  lbA << 2, -3;
  ubA << kInf, kInf;
  lb << -kInf, -kInf;
  ub << kInf, kInf;
  ActiveSetQp<> s(2, 2);
  EXPECT_EQ(s.solve(H, h, A, lb, ub, lbA, ubA), QpStatus::Infeasible);
}

TEST(QpInfeasible, RowOutsideTheBoxIsInfeasible) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Identity(3, 3);
  Eigen::VectorXd h = Eigen::VectorXd::Ones(3);
  Eigen::MatrixXd A = Eigen::MatrixXd::Ones(1, 3);
  Eigen::VectorXd lbA(1), ubA(1), lb = Eigen::VectorXd::Zero(3), ub = Eigen::VectorXd::Ones(3);
  lbA << 3.5;
  ubA << kInf;
  ActiveSetQp<> s(3, 1);
  EXPECT_EQ(s.solve(H, h, A, lb, ub, lbA, ubA), QpStatus::Infeasible);
}

TEST(QpInfeasible, InconsistentEqualitiesAreInfeasible) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Identity(3, 3);
  Eigen::VectorXd h = Eigen::VectorXd::Zero(3);
  Eigen::MatrixXd A(3, 3);
  A << 1, 0, 1, 0, 1, 1, 1, 1, 2;  // row 3 = row 1 + row 2
  Eigen::VectorXd b(3), lb = Eigen::VectorXd::Constant(3, -kInf), ub = -lb;
  b << 1, 1, 3;  // but 1 + 1 != 3
  ActiveSetQp<> s(3, 3);
  EXPECT_EQ(s.solve(H, h, A, lb, ub, b, b), QpStatus::Infeasible);
}

TEST(QpInfeasible, ZeroRowWithPositiveLowerBoundIsInfeasible) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Identity(2, 2);
  Eigen::VectorXd h = Eigen::VectorXd::Zero(2);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(1, 2);
  Eigen::VectorXd lbA(1), ubA(1), lb = Eigen::VectorXd::Constant(2, -kInf), ub = -lb;
  lbA << 1e-3;
  ubA << kInf;
  ActiveSetQp<> s(2, 1);
  EXPECT_EQ(s.solve(H, h, A, lb, ub, lbA, ubA), QpStatus::Infeasible);
}

// Found by tests/fuzz/fuzz_qp: a finite row bound that overflows when the row is scaled to unit
// norm
// (-4.49e306 / 0.0039 < -DBL_MAX) became -inf on both sides of an equality, so the row was never
// checked and the solver returned Optimal at a point that violates it by 4e306.
TEST(QpInfeasible, RowBoundOverflowingInTheScalingIsNotOptimal) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(1, 1);
  Eigen::VectorXd h(1), lb(1), ub(1), lbA(3), ubA(3);
  Eigen::MatrixXd A(3, 1);
  h << -32.53515625;
  lb << -kInf;
  ub << 3.1015625;
  A << -15.74609375, -0.00390625, 0;
  lbA << -32.53515625, -4.4941494695841558e+306, -kInf;
  ubA << -32.53515625, -4.4941494695841558e+306, 122.4765625;
  ActiveSetQp<> s(1, 3);
  EXPECT_EQ(s.solve(H, h, A, lb, ub, lbA, ubA), QpStatus::Infeasible);
  EXPECT_EQ(s.solveHot(h, lb, ub, lbA, ubA), QpStatus::Infeasible);
  // Only the relaxed side overflows (-0.0039 z <= huge holds for every double z): Optimal.
  lbA(1) = -kInf;
  ubA(1) = 4.4941494695841558e+306;
  EXPECT_EQ(s.solve(H, h, A, lb, ub, lbA, ubA), QpStatus::Optimal);
  EXPECT_NEAR(s.primal()(0), 32.53515625 / 15.74609375, 1e-9);
  // A lower bound that overflows to +inf cannot hold either (-0.0039 z >= 4.49e306).
  lbA(1) = 4.4941494695841558e+306;
  ubA(1) = kInf;
  EXPECT_EQ(s.solveHot(h, lb, ub, lbA, ubA), QpStatus::Infeasible);
  EXPECT_EQ(s.solve(H, h, A, lb, ub, lbA, ubA), QpStatus::Infeasible);
}

// Found by tests/fuzz/fuzz_qp (tests/fuzz/findings/fuzz_qp_zero_row_tolerance.bin): z_0 >= -70.82
// against the fixed z_0 = -71.54, next to a row of norm 1e154. The zero-row test was relative to
// the largest row norm, so the unit row counted as zero (0 lies in its bounds), was never checked,
// and the solver returned Optimal. Whether a row is zero is now decided by its own norm.
TEST(QpInfeasible, AHugeRowDoesNotMakeOrdinaryRowsZero) {
  Eigen::MatrixXd H(4, 4), A(3, 4);
  H << 13.386022806167603, 4.7582639455795288, 18.947305202484131, -23.024923920631409,
      4.7582639455795288, 1.6913967728614807, 6.7351057529449463, -8.1845569014549255,
      18.947305202484131, 6.7351057529449463, 26.819046974182129, -32.590730428695679,
      -23.024923920631409, -8.1845569014549255, -32.590730428695679, 39.604528486728668;
  A << 1, 0, 0, 0, 13.96875, -4.7034962426652197e-95, 0, -1e154, 0, 28.828125, 0, 0;
  Eigen::VectorXd h(4), lb(4), ub(4), lbA(3), ubA(3);
  h << 20.796875, 1e-160, -111.8046875, 123.11328125;
  lbA << -70.823671875000002, 1e-160, -kInf;
  ubA << kInf, 1e-160, kInf;
  lb << -71.5390625, -kInf, -17.0703125, 0;
  ub << -71.5390625, 117.96875, 0, 17.0703125;
  ActiveSetQp<> s(4, 3);
  EXPECT_EQ(s.solve(H, h, A, lb, ub, lbA, ubA), QpStatus::Infeasible);
  // Without the contradiction (z_0 >= -72) the same QP is solved, the huge row active.
  lbA(0) = -72;
  ASSERT_EQ(s.solve(H, h, A, lb, ub, lbA, ubA), QpStatus::Optimal);
  EXPECT_LT(s.info().maxResidual(), 1e-8);
  EXPECT_NEAR(s.primal()(0), -71.5390625, 1e-12);
  // A row of norm 1e-15 is a zero row whatever the others: 0 outside its bounds is Infeasible.
  A.row(2) << 1e-15, 0, 0, 0;
  lbA(2) = 1e-3;
  EXPECT_EQ(s.solve(H, h, A, lb, ub, lbA, ubA), QpStatus::Infeasible);
}

// Found by tests/fuzz/fuzz_qp (finding 7, tests/fuzz/corpus/fuzz_qp/finding7_cancellation.bin):
// rows 0 and 1 are parallel with opposite signs (a z >= -15.44 and -10 a z >= 170.7: infeasible), H
// is semidefinite and z_3 is fixed at 1e150. The solver ended at z ~ (0, 108.6, -1.2e151, 1e150),
// where both rows evaluate to 0 by cancellation of terms of 1e151 (rounding error ~1e136), and
// the certificate read them as satisfied: Optimal. A row value is now trusted only up to its
// rounding error, so such a point cannot pass as feasible. (The path to that point is the one of
// the sanitized build and of builds without -march=native; GCC -O3 -march=native contracts the
// products differently and ends in NumericalFailure with or without the fix.)
template <class Qp>
void checkCancellingRowsAreNotOptimal(Qp& s) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(4, 4), A(3, 4);
  H(0, 0) = 1.1382639408111572;
  A << -108.64453125, 88.05078125, -7.19140625, -83.65234375, 1086.4453125, -880.5078125,
      71.9140625, 836.5234375, 0, 0, 0, 0;
  Eigen::VectorXd h = Eigen::VectorXd::Zero(4), lb(4), ub(4), lbA(3), ubA(3);
  lbA << -15.439177766509591, 170.703125, -kInf;
  ubA << kInf, kInf, kInf;
  lb << 0, 0, -kInf, 1e150;
  ub << 17.0703125, 108.64453125, kInf, 1e150;
  const QpStatus st = s.solve(H, h, A, lb, ub, lbA, ubA);
  EXPECT_NE(st, QpStatus::Optimal);
  EXPECT_TRUE(st == QpStatus::Infeasible || st == QpStatus::NumericalFailure) << toString(st);
  // The same contradiction at an ordinary scale (z_3 fixed at 1) is proven Infeasible, and
  // consistent rows (-10 a z >= -170.7) are solved: the certificate is not stricter than needed.
  lb(3) = ub(3) = 1;
  EXPECT_EQ(s.solve(H, h, A, lb, ub, lbA, ubA), QpStatus::Infeasible);
  lbA(1) = -170.703125;
  ASSERT_EQ(s.solve(H, h, A, lb, ub, lbA, ubA), QpStatus::Optimal);
  EXPECT_LT(s.info().maxResidual(), 1e-8);
}

TEST(QpInfeasible, RowValuesThatCancelDoNotCertifyAnInfeasiblePoint) {
  ActiveSetQp<> dynamic_size(4, 3);
  checkCancellingRowsAreNotOptimal(dynamic_size);
  ActiveSetQp<4, 3> fixed_size;
  checkCancellingRowsAreNotOptimal(fixed_size);
}

TEST(QpInfeasible, RandomInfeasibleFamiliesAreNeverOptimal) {
  // Random feasible QPs plus rows that no point of the box can satisfy, or pairs of rows that
  // contradict each other, hidden among the others.
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> U01(0, 1);
  int infeasible = 0, total = 0;
  for (int t = 0; t < 1000; ++t) {
    const int n = 2 + t % 30, m = t % 40;
    test::RandomQp q = test::makeRandomQp(rng, n, m, 0.5, true);
    // Make the box bounded so a row can exceed it.
    for (int j = 0; j < n; ++j) {
      if (!std::isfinite(q.lb(j))) q.lb(j) = q.z(j) - 2;
      if (!std::isfinite(q.ub(j))) q.ub(j) = q.z(j) + 2;
    }
    Eigen::RowVectorXd a = Eigen::RowVectorXd::NullaryExpr(n, [&] { return U01(rng) - 0.5; });
    if (t % 2 == 0) {
      // a'z >= max over the box + margin.
      double best = 0;
      for (int j = 0; j < n; ++j) best += std::max(a(j) * q.lb(j), a(j) * q.ub(j));
      q.A.conservativeResize(m + 1, Eigen::NoChange);
      q.lbA.conservativeResize(m + 1);
      q.ubA.conservativeResize(m + 1);
      q.A.row(m) = a * (t % 4 == 0 ? 1e-4 : 1.0);
      q.lbA(m) = (best + 1e-3 * a.norm()) * (t % 4 == 0 ? 1e-4 : 1.0);
      q.ubA(m) = kInf;
    } else {
      // a'z >= c + 1e-3 and 2 a'z <= 2c.
      const double c = a * q.z;
      q.A.conservativeResize(m + 2, Eigen::NoChange);
      q.lbA.conservativeResize(m + 2);
      q.ubA.conservativeResize(m + 2);
      q.A.row(m) = a;
      q.lbA(m) = c + 1e-3 * a.norm();
      q.ubA(m) = kInf;
      q.A.row(m + 1) = 2 * a;
      q.lbA(m + 1) = -kInf;
      q.ubA(m + 1) = 2 * c;
    }
    ActiveSetQp<> s(n, int(q.A.rows()));
    const QpStatus st = s.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA);
    ++total;
    EXPECT_NE(st, QpStatus::Optimal) << "problem " << t;
    if (st == QpStatus::Infeasible) ++infeasible;
  }
  std::printf("random infeasible QPs: %d of %d reported Infeasible\n", infeasible, total);
  EXPECT_EQ(infeasible, total);
}

}  // namespace
}  // namespace pnmpc::qp
