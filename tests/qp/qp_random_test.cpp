// KKT certificate on many random strictly convex QPs with many active constraints.
#include <gtest/gtest.h>

#include <random>

#include "pnmpc/core/qp/active_set.hpp"
#include "qp/qp_test_util.hpp"

namespace pnmpc::qp {
namespace {

TEST(QpRandom, KktCertificateOnTenThousandRandomQps) {
  std::mt19937 rng(20261212);
  std::uniform_int_distribution<int> nDist(2, 120);
  int failures = 0, total = 0;
  long iters = 0;
  double worst = 0;
  for (int t = 0; t < 10000; ++t) {
    const int n = t < 9000 ? nDist(rng) % 40 + 2 : nDist(rng);
    const int m =
        std::uniform_int_distribution<int>(0, t < 9000 ? 3 * n : std::min(320, 3 * n))(rng);
    test::RandomQp q = test::makeRandomQp(rng, n, m);
    ActiveSetQp<> s(n, m);
    const QpStatus st = s.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA);
    ++total;
    iters += s.info().iterations;
    const double kkt = test::independentKkt(q, s);
    worst = std::max(worst, std::max(kkt, s.info().maxResidual()));
    if (st != QpStatus::Optimal || kkt > 1e-8 || s.info().maxResidual() > 1e-8) {
      if (failures < 10) {
        ADD_FAILURE() << "problem " << t << " n=" << n << " m=" << m << " status " << toString(st)
                      << " kkt " << kkt << " info " << s.info().maxResidual();
      }
      ++failures;
    }
  }
  EXPECT_EQ(failures, 0);
  std::printf("random QPs: %d solved, mean iterations %.1f, worst residual %.2e\n", total,
              double(iters) / total, worst);
}

// Rows that are zero beyond a prefix (condensed MPC's block triangle) take the solver's
// row-prefix products (four rows at a time up to the longest of the four, m % 4 rows apart);
// the certificate is computed independently from the dense A.
TEST(QpRandom, KktCertificateOnBlockTriangularRows) {
  std::mt19937 rng(20261213);
  int failures = 0;
  double worst = 0;
  for (int t = 0; t < 2000; ++t) {
    const int n = std::uniform_int_distribution<int>(2, t < 1800 ? 40 : 120)(rng);
    const int m = std::uniform_int_distribution<int>(1, std::min(320, 3 * n))(rng);
    test::RandomQp q = test::makeRandomQp(rng, n, m, 0.5, true, /*prefix_rows=*/true);
    ActiveSetQp<> s(n, m);
    const QpStatus st = s.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA);
    // A hot start from the same data must reproduce it (the hot path's products).
    const QpStatus st_hot = s.solveHot(q.h, q.lb, q.ub, q.lbA, q.ubA);
    const double kkt = test::independentKkt(q, s);
    worst = std::max(worst, kkt);
    if (st != QpStatus::Optimal || st_hot != QpStatus::Optimal || kkt > 1e-8) {
      if (failures < 10) {
        ADD_FAILURE() << "problem " << t << " n=" << n << " m=" << m << " status " << toString(st)
                      << " / " << toString(st_hot) << " kkt " << kkt;
      }
      ++failures;
    }
  }
  EXPECT_EQ(failures, 0);
  std::printf("block-triangular QPs: worst residual %.2e\n", worst);
}

// A row-major A (the condensing's) takes scaleRows' single-pass path: row lengths found on the
// input, and A_ cleared only where the last solve wrote. One solver per size solves 40 problems
// in a row whose row lengths shrink and grow at random, with zero rows, and a NaN now and then;
// each result must equal a fresh solver's on the column-major copy, and be certified.
TEST(QpRandom, RowMajorRowsWithChangingLengthsMatchAFreshColumnMajorSolve) {
  std::mt19937 rng(20261217);
  std::uniform_real_distribution<double> U01(0.0, 1.0);
  int failures = 0, invalid = 0, solved = 0;
  double worst = 0.0;
  for (int size = 0; size < 25; ++size) {
    const int n = std::uniform_int_distribution<int>(2, 90)(rng);
    const int m = std::uniform_int_distribution<int>(1, std::min(260, 3 * n))(rng);
    ActiveSetQp<> reused(n, m);
    for (int t = 0; t < 40; ++t) {
      test::RandomQp q = test::makeRandomQp(rng, n, m, 0.5, true, /*prefix_rows=*/true);
      for (int i = 0; i < m; ++i) {  // shorter rows than the generator's, now and then
        if (U01(rng) < 0.3) {
          const int len = std::uniform_int_distribution<int>(0, n)(rng);
          q.A.row(i).tail(n - len).setZero();
          const double v = q.A.row(i).dot(q.z);  // z stays feasible, the row inactive
          q.lbA(i) = v - 1.0;
          q.ubA(i) = v + 1.0;
        }
      }
      const bool poison = U01(rng) < 0.05;
      if (poison) q.A(std::uniform_int_distribution<int>(0, m - 1)(rng), 0) = NAN;
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Ar = q.A;
      const QpStatus st = reused.solve(q.H, q.h, Ar, q.lb, q.ub, q.lbA, q.ubA);
      ActiveSetQp<> fresh(n, m);
      const QpStatus st_ref = fresh.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA);
      bool ok = st == st_ref;
      if (poison) {
        ok = ok && st == QpStatus::InvalidInput;
        ++invalid;
      } else {
        const double dz = (reused.primal() - fresh.primal()).lpNorm<Eigen::Infinity>() /
                          (1.0 + fresh.primal().lpNorm<Eigen::Infinity>());
        const double kkt = test::independentKkt(q, reused);
        worst = std::max({worst, dz, kkt});
        ok = ok && st == QpStatus::Optimal && dz < 1e-8 && kkt < 1e-8;
        ++solved;
      }
      if (!ok) {
        if (failures < 10)
          ADD_FAILURE() << "size " << size << " problem " << t << " n=" << n << " m=" << m
                        << " status " << toString(st) << " vs " << toString(st_ref);
        ++failures;
      }
    }
  }
  EXPECT_EQ(failures, 0);
  EXPECT_GT(invalid, 0) << "the NaN case should have come up";
  std::printf("row-major reuse: %d solved, %d NaN inputs rejected, worst difference %.2e\n", solved,
              invalid, worst);
}

}  // namespace
}  // namespace pnmpc::qp
