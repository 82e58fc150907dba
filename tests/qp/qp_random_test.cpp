// KKT certificate on many random strictly convex QPs with many active constraints.
#include <gtest/gtest.h>

#include <random>
#include <vector>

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

// The solver evaluates H z of its stationarity residual through its Cholesky factor
// (computeOutputs): the residual it reports must be the one H gives, to round-off, for positive
// definite H and for semidefinite H (regularised: L L' = P (H + delta I) P), cold and after hot
// starts that move the point.
TEST(QpRandom, StationarityThroughTheFactorMatchesTheResidualWithH) {
  std::mt19937 rng(20261218);
  std::normal_distribution<double> N01(0.0, 1.0);
  double worst = 0, largest = 0;
  int solves = 0, regularised = 0;
  for (int t = 0; t < 600; ++t) {
    const int n = std::uniform_int_distribution<int>(2, t < 500 ? 40 : 100)(rng);
    const int m = std::uniform_int_distribution<int>(0, 2 * n)(rng);
    test::RandomQp q = test::makeRandomQp(rng, n, m, 0.5, true, /*prefix_rows=*/t % 2 == 0);
    if (t % 3 == 0) {  // semidefinite: rank n / 2, the same optimum and multipliers
      Eigen::MatrixXd B(n, std::max(1, n / 2));
      for (int i = 0; i < B.size(); ++i) B.data()[i] = N01(rng);
      const Eigen::VectorXd Ny = q.h + q.H * q.z;  // yb + A'yc
      q.H = B * B.transpose() / n;
      q.h = Ny - q.H * q.z;
    }
    ActiveSetQp<> s(n, m);
    for (int k = 0; k < 3; ++k) {
      const QpStatus st = k == 0 ? s.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA)
                                 : s.solveHot(q.h, q.lb, q.ub, q.lbA, q.ubA);
      if (st != QpStatus::Optimal) continue;
      const Eigen::VectorXd Hz = q.H * s.primal();
      const Eigen::VectorXd Ay = q.A.transpose() * s.dualRows();
      const Eigen::VectorXd r = Hz + q.h - s.dualBounds() - Ay;
      const double ref =
          std::max({1.0, Hz.lpNorm<Eigen::Infinity>(), q.h.lpNorm<Eigen::Infinity>(),
                    s.dualBounds().lpNorm<Eigen::Infinity>(), Ay.lpNorm<Eigen::Infinity>()});
      const double with_h = r.lpNorm<Eigen::Infinity>() / ref;
      const double diff = std::abs(s.info().stationarity - with_h);
      worst = std::max(worst, diff);
      largest = std::max(largest, with_h);
      ++solves;
      regularised += s.info().regularisation > 0 ? 1 : 0;
      EXPECT_LT(diff, 1e-12) << "problem " << t << " solve " << k << " n=" << n << " m=" << m
                             << ": reported " << s.info().stationarity << ", with H " << with_h;
      q.h += 0.1 * Eigen::VectorXd::NullaryExpr(n, [&] { return N01(rng); });  // move the point
    }
  }
  EXPECT_GT(solves, 1500);
  EXPECT_GT(regularised, 400);
  std::printf(
      "stationarity through the factor: %d solves (%d regularised), largest %.2e, "
      "worst difference to H's %.2e\n",
      solves, regularised, largest, worst);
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

// QpSettings::reference_unit_rows: one solver per size with the setting solves 40 problems in a
// row; the rows are scaled to unit norm (zero rows kept) in most of them and left as generated
// (so copied) in the others, with a NaN now and then. Each must be read in place exactly when
// every row is unit or zero, be certified, and give a fresh copying solver's objective, also
// after a hot start with a new h; referenced and copied problems alternate, so A_'s zeros beyond
// the copied row lengths must survive the referenced solves in between. (Solutions are compared
// by objective: the reused solver starts from the last problem's working set, and a few of
// these random problems have two working sets that both satisfy the KKT conditions to 1e-10,
// with solutions 1e-6 apart and objectives 1e-12 apart, whether the rows are referenced or not.)
TEST(QpRandom, ReferencedUnitRowsGiveTheCopyingSolversSolution) {
  std::mt19937 rng(20261218);
  std::uniform_real_distribution<double> U01(0.0, 1.0);
  int failures = 0, referenced = 0, copied = 0, invalid = 0;
  double worst_kkt = 0.0, worst_obj = 0.0, worst_dz = 0.0;
  const auto rel = [](double a, double b) { return std::abs(a - b) / std::max(1.0, std::abs(b)); };
  for (int size = 0; size < 25; ++size) {
    const int n = std::uniform_int_distribution<int>(2, 90)(rng);
    const int m = std::uniform_int_distribution<int>(1, std::min(260, 3 * n))(rng);
    QpSettings settings;
    settings.reference_unit_rows = true;
    ActiveSetQp<> reused(n, m, settings);
    for (int t = 0; t < 40; ++t) {
      test::RandomQp q = test::makeRandomQp(rng, n, m, 0.5, true, /*prefix_rows=*/true);
      if (U01(rng) < 0.7) {
        for (int i = 0; i < m; ++i) {
          const double s = q.A.row(i).norm();
          if (s == 0.0) continue;
          q.A.row(i) /= s;
          q.lbA(i) /= s;
          q.ubA(i) /= s;
        }
      }
      const bool poison = U01(rng) < 0.05;
      if (poison) q.A(std::uniform_int_distribution<int>(0, m - 1)(rng), 0) = NAN;
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Ar = q.A;
      bool all_unit = !poison;
      for (int i = 0; i < m && all_unit; ++i) {
        const double s2 = Ar.row(i).squaredNorm();
        all_unit = s2 == 0.0 || std::abs(s2 - 1.0) <= kUnitRowTol;
      }
      const QpStatus st = reused.solve(q.H, q.h, Ar, q.lb, q.ub, q.lbA, q.ubA);
      ActiveSetQp<> fresh(n, m);
      const QpStatus st_ref = fresh.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA);
      bool ok = st == st_ref && reused.info().rows_referenced == all_unit &&
                !fresh.info().rows_referenced;
      if (poison) {
        ok = ok && st == QpStatus::InvalidInput;
        ++invalid;
      } else {
        (all_unit ? referenced : copied) += 1;
        const double kkt = test::independentKkt(q, reused);
        const double obj = rel(reused.info().objective, fresh.info().objective);
        worst_dz = std::max(worst_dz, (reused.primal() - fresh.primal()).lpNorm<Eigen::Infinity>());
        // A hot start with a new h reads the rows again.
        Eigen::VectorXd h2 = q.h;
        for (int j = 0; j < n; ++j) h2(j) += 0.1 * (U01(rng) - 0.5);
        const QpStatus hot = reused.solveHot(h2, q.lb, q.ub, q.lbA, q.ubA);
        const QpStatus hot_ref = fresh.solveHot(h2, q.lb, q.ub, q.lbA, q.ubA);
        q.h = h2;
        const double kkt_hot = test::independentKkt(q, reused);
        const double obj_hot = rel(reused.info().objective, fresh.info().objective);
        worst_kkt = std::max({worst_kkt, kkt, kkt_hot});
        worst_obj = std::max({worst_obj, obj, obj_hot});
        ok = ok && st == QpStatus::Optimal && kkt < 1e-8 && obj < 1e-9 && hot == hot_ref &&
             hot == QpStatus::Optimal && kkt_hot < 1e-8 && obj_hot < 1e-9 &&
             reused.info().rows_referenced == all_unit;
      }
      if (!ok) {
        if (failures < 10)
          ADD_FAILURE() << "size " << size << " problem " << t << " n=" << n << " m=" << m
                        << " status " << toString(st) << " vs " << toString(st_ref)
                        << " referenced " << reused.info().rows_referenced << " expected "
                        << all_unit;
        ++failures;
      }
    }
  }
  EXPECT_EQ(failures, 0);
  EXPECT_GT(referenced, 100);
  EXPECT_GT(copied, 50);
  EXPECT_GT(invalid, 0) << "the NaN case should have come up";
  std::printf(
      "unit rows referenced: %d, copied: %d, NaN inputs rejected: %d; worst KKT %.1e, objective "
      "%.1e, |dz| %.1e\n",
      referenced, copied, invalid, worst_kkt, worst_obj, worst_dz);
}

// ActiveSetQp::declareRows: unit rows with prefix structure, solved by a solver that scans them
// (reference_unit_rows), by one given their exact lengths and by one given upper bounds (n, or
// the length rounded up to a multiple of 4), all cold: the same status and working-set size,
// solutions within 1e-12 max(1, |z|), certified. The declaration holds for one solve only (the next
// one, undeclared, scans and reads in place again), lengths outside [0, n] fall back to the scan,
// and a NaN in a declared row is never Optimal.
TEST(QpRandom, DeclaredRowsGiveTheScannedSolution) {
  std::mt19937 rng(20261220);
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  int failures = 0, checked = 0, poisoned = 0;
  double worst = 0.0;
  QpSettings settings;
  settings.reference_unit_rows = true;
  for (int t = 0; t < 120; ++t) {
    const int n = std::uniform_int_distribution<int>(2, 90)(rng);
    const int m = std::uniform_int_distribution<int>(1, std::min(260, 3 * n))(rng);
    test::RandomQp q = test::makeRandomQp(rng, n, m, 0.5, true, /*prefix_rows=*/true);
    std::vector<int> exact(m), rounded(m), full(m, n);
    for (int i = 0; i < m; ++i) {
      const double s = q.A.row(i).norm();
      int len = n;
      while (len > 0 && q.A(i, len - 1) == 0.0) --len;
      exact[i] = len;
      rounded[i] = std::min(n, (len + 3) / 4 * 4);
      if (s == 0.0) {
        full[i] = 0;  // a zero row declared zero (declared n it would read as a unit row)
        continue;
      }
      q.A.row(i) /= s;
      q.lbA(i) /= s;
      q.ubA(i) /= s;
    }
    const RowMajor Ar = q.A;
    ActiveSetQp<> scan(n, m, settings), ex(n, m, settings), up(n, m, settings), rd(n, m, settings);
    const QpStatus st = scan.solve(q.H, q.h, Ar, q.lb, q.ub, q.lbA, q.ubA);
    ex.declareRows(exact.data());
    const QpStatus st_ex = ex.solve(q.H, q.h, Ar, q.lb, q.ub, q.lbA, q.ubA);
    up.declareRows(full.data());
    const QpStatus st_up = up.solve(q.H, q.h, Ar, q.lb, q.ub, q.lbA, q.ubA);
    rd.declareRows(rounded.data());
    const QpStatus st_rd = rd.solve(q.H, q.h, Ar, q.lb, q.ub, q.lbA, q.ubA);
    // Declared lengths change where the F^-1 a solves start (and so their rounding): the
    // solutions agree to round-off relative to |z| (absolute 1e-12 failed once at -O1, problem
    // 105: 1.03e-12).
    const double tol = 1e-12 * std::max(1.0, scan.primal().lpNorm<Eigen::Infinity>());
    double d = 0.0;
    for (const ActiveSetQp<>* o : {&ex, &up, &rd})
      d = std::max(d, (o->primal() - scan.primal()).lpNorm<Eigen::Infinity>());
    worst = std::max(worst, d);
    bool ok = st == QpStatus::Optimal && st_ex == st && st_up == st && st_rd == st && d < tol &&
              ex.info().working_set_size == scan.info().working_set_size &&
              up.info().working_set_size == scan.info().working_set_size &&
              ex.info().rows_referenced && up.info().rows_referenced &&
              test::independentKkt(q, ex) < 1e-8 && test::independentKkt(q, up) < 1e-8;
    // One solve only: the next one scans (and still reads the unit rows in place).
    ok = ok && ex.solve(q.H, q.h, Ar, q.lb, q.ub, q.lbA, q.ubA) == st &&
         ex.info().rows_referenced && (ex.primal() - scan.primal()).lpNorm<Eigen::Infinity>() < tol;
    // A length outside [0, n]: the declaration is ignored, A scanned.
    std::vector<int> bad = exact;
    bad[std::uniform_int_distribution<int>(0, m - 1)(rng)] = t % 2 == 0 ? -1 : n + 1;
    ex.declareRows(bad.data());
    ok = ok && ex.solve(q.H, q.h, Ar, q.lb, q.ub, q.lbA, q.ubA) == st &&
         (ex.primal() - scan.primal()).lpNorm<Eigen::Infinity>() < tol;
    // A NaN inside a declared row's length: not Optimal.
    int row = -1;
    for (int i = 0; i < m && row < 0; ++i)
      if (exact[i] > 0) row = i;
    if (row >= 0) {
      RowMajor An = Ar;
      An(row, exact[row] - 1) = NAN;
      ActiveSetQp<> nan(n, m, settings);
      nan.declareRows(exact.data());
      ok = ok && nan.solve(q.H, q.h, An, q.lb, q.ub, q.lbA, q.ubA) != QpStatus::Optimal;
      ++poisoned;
    }
    ++checked;
    if (!ok) {
      if (failures < 10)
        ADD_FAILURE() << "problem " << t << " n=" << n << " m=" << m << " status " << toString(st)
                      << " / " << toString(st_ex) << " / " << toString(st_up) << " / "
                      << toString(st_rd) << " |dz| " << d << " |z| "
                      << scan.primal().lpNorm<Eigen::Infinity>();
      ++failures;
    }
  }
  EXPECT_EQ(failures, 0);
  EXPECT_GT(poisoned, 100);
  std::printf("declared rows: %d problems, worst |dz| against the scan %.1e\n", checked, worst);
}

// A solver copied with the matrix it references reads the copy after rebindRows: the original
// matrix can then change (here: be overwritten with NaN) without reaching the copy's hot start
// (a Shooting object copied with its condensing does this before every hot start).
TEST(QpRandom, ACopiedSolverRebindsToItsOwnCopyOfTheRows) {
  std::mt19937 rng(20261219);
  test::RandomQp q = test::makeRandomQp(rng, 30, 60, 0.5, false, /*prefix_rows=*/true);
  for (int i = 0; i < 60; ++i) {
    const double s = q.A.row(i).norm();
    if (s == 0.0) continue;
    q.A.row(i) /= s;
    q.lbA(i) /= s;
    q.ubA(i) /= s;
  }
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  QpSettings settings;
  settings.reference_unit_rows = true;
  RowMajor A1 = q.A;
  ActiveSetQp<> a(30, 60, settings);
  ASSERT_EQ(a.solve(q.H, q.h, A1, q.lb, q.ub, q.lbA, q.ubA), QpStatus::Optimal);
  ASSERT_TRUE(a.info().rows_referenced);
  const Eigen::VectorXd z = a.primal();
  ActiveSetQp<> b = a;
  const RowMajor A2 = A1;
  ASSERT_TRUE(b.rebindRows(A2));
  A1.setConstant(NAN);
  ASSERT_EQ(b.solveHot(q.h, q.lb, q.ub, q.lbA, q.ubA), QpStatus::Optimal);
  EXPECT_LT((b.primal() - z).lpNorm<Eigen::Infinity>(), 1e-12);
  ActiveSetQp<> copying(30, 60);
  ASSERT_EQ(copying.solve(q.H, q.h, A2, q.lb, q.ub, q.lbA, q.ubA), QpStatus::Optimal);
  EXPECT_FALSE(copying.rebindRows(A2)) << "nothing to rebind when the rows were copied";
}

}  // namespace
}  // namespace pnmpc::qp
