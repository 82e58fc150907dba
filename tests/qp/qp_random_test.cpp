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

}  // namespace
}  // namespace pnmpc::qp
