// Warm start (new matrices, stored working set) and hot start (vectors only) on perturbed
// sequences and on the condensed-MPC sequence ../shared/qpseq/ts2ms: same solutions as a cold
// solve, fewer iterations.
#include <gtest/gtest.h>

#include <fstream>
#include <limits>
#include <memory>
#include <random>

#include "pnmpc/core/qp/active_set.hpp"
#include "pnmpc/core/qp/qp_io.hpp"
#include "pnmpc/core/qp/qp_sequence.hpp"
#include "qp/qp_test_util.hpp"

namespace pnmpc::qp {
namespace {

// factor() then solveHot() is solve() split in two: along drifting sequences (new H and A every
// step; the vectors factor() gets are not those the hot start solves with) it reaches the same
// point by the same iterations as a solve() from the same working set, bit for bit, for
// positive definite H and for semidefinite H (regularised, proximal iterations), and the same
// status when the drift makes the rows infeasible. A factor() that fails leaves no factors.
TEST(QpWarmStart, FactorThenHotStartIsSolveInTwoParts) {
  std::mt19937 rng(20261222);
  std::normal_distribution<double> N01;
  int solved = 0, regularised = 0, infeasible = 0, changed = 0;
  for (int seq = 0; seq < 80; ++seq) {
    const int n = std::uniform_int_distribution<int>(3, 40)(rng);
    const int m = std::uniform_int_distribution<int>(0, 2 * n)(rng);
    test::RandomQp q = test::makeRandomQp(rng, n, m, 0.6);
    const bool semidefinite = seq % 3 == 0;  // rank n / 2 along the whole sequence
    Eigen::MatrixXd B(n, std::max(1, n / 2));
    for (int i = 0; i < B.size(); ++i) B.data()[i] = N01(rng);
    if (semidefinite) q.H = B * B.transpose() / n;
    ActiveSetQp<> whole(n, m), split(n, m);
    ASSERT_EQ(whole.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA),
              split.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA));
    for (int step = 0; step < 12; ++step) {
      // New matrices, and the vectors factor() sees ("predicted")...
      if (semidefinite) {
        B += 0.05 * Eigen::MatrixXd::NullaryExpr(B.rows(), B.cols(), [&] { return N01(rng); });
        q.H = B * B.transpose() / n;
      } else {
        Eigen::MatrixXd E = 0.05 * Eigen::MatrixXd::NullaryExpr(n, n, [&] { return N01(rng); });
        q.H += E * E.transpose();
      }
      if (m > 0) q.A += 0.02 * Eigen::MatrixXd::NullaryExpr(m, n, [&] { return N01(rng); });
      test::RandomQp p = q;
      for (int i = 0; i < n; ++i) q.h(i) += 0.3 * N01(rng);
      // ... then those solveHot() gets ("measured"): h and every bound moved again.
      const double spread = step == 11 && seq % 5 == 0 ? 50.0 : 0.05;  // sometimes infeasible
      for (int i = 0; i < n; ++i) {
        const double s = 0.05 * N01(rng);
        q.lb(i) += s;
        q.ub(i) += s;
      }
      for (int i = 0; i < m; ++i) {
        const double s = spread * N01(rng);
        q.lbA(i) += s;
        q.ubA(i) += s;
      }
      const QpStatus st_whole = whole.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA);
      ASSERT_EQ(split.factor(q.H, p.h, q.A, p.lb, p.ub, p.lbA, p.ubA), QpStatus::Optimal);
      const QpStatus st_split = split.solveHot(q.h, q.lb, q.ub, q.lbA, q.ubA);
      ASSERT_EQ(st_split, st_whole) << "sequence " << seq << " step " << step;
      EXPECT_TRUE(split.info().factorisation_reused) << seq << " " << step;
      EXPECT_EQ(split.info().iterations, whole.info().iterations) << seq << " " << step;
      EXPECT_EQ(split.info().regularisation, whole.info().regularisation);
      EXPECT_EQ((split.primal() - whole.primal()).lpNorm<Eigen::Infinity>(), 0.0)
          << seq << " " << step;
      for (int c = 0; c < n + m; ++c)
        ASSERT_EQ(split.workingSet()(c), whole.workingSet()(c)) << seq << " " << step;
      if (st_whole == QpStatus::Optimal) {
        ++solved;
        regularised += whole.info().regularisation > 0 ? 1 : 0;
        changed += whole.info().iterations > 0 ? 1 : 0;
        EXPECT_LT(test::independentKkt(q, split), 1e-8) << seq << " " << step;
      } else {
        ++infeasible;
        break;  // the working sets after a failure are not compared further
      }
    }
  }
  EXPECT_GT(solved, 550);
  EXPECT_GT(regularised, 150);
  EXPECT_GT(changed, 400);
  EXPECT_GT(infeasible, 5);
  std::printf(
      "factor + hot start vs solve: %d solved (%d regularised, %d with iterations), %d "
      "infeasible, all bit for bit\n",
      solved, regularised, changed, infeasible);

  // A factor() that fails (a non-finite H) leaves nothing a hot start could use.
  const int n = 6, m = 4;
  test::RandomQp q = test::makeRandomQp(rng, n, m);
  ActiveSetQp<> s(n, m);
  ASSERT_EQ(s.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA), QpStatus::Optimal);
  Eigen::MatrixXd bad = q.H;
  bad(2, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(s.factor(bad, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA), QpStatus::InvalidInput);
  EXPECT_EQ(s.solveHot(q.h, q.lb, q.ub, q.lbA, q.ubA), QpStatus::InvalidInput);
}

TEST(QpWarmStart, PerturbedSequencesNeedFewerIterationsWithTheSameSolutions) {
  std::mt19937 rng(51);
  std::normal_distribution<double> N01;
  long cold_iters = 0, hot_iters = 0, warm_iters = 0;
  for (int seq = 0; seq < 20; ++seq) {
    const int n = 30, m = 60;
    test::RandomQp base = test::makeRandomQp(rng, n, m, 0.7);
    ActiveSetQp<> hot(n, m), warm(n, m);
    ASSERT_EQ(hot.solve(base.H, base.h, base.A, base.lb, base.ub, base.lbA, base.ubA),
              QpStatus::Optimal);
    ASSERT_EQ(warm.solve(base.H, base.h, base.A, base.lb, base.ub, base.lbA, base.ubA),
              QpStatus::Optimal);
    test::RandomQp q = base;
    Eigen::VectorXd zf = base.z;  // a point kept feasible by the translations below
    for (int step = 0; step < 20; ++step) {
      // Small drift of the vectors (hot) and of the matrices too (warm). The constraint set
      // is translated by a small shift (so it stays feasible), h drifts freely.
      for (int i = 0; i < n; ++i) q.h(i) += 0.02 * N01(rng);
      const Eigen::VectorXd shift =
          Eigen::VectorXd::NullaryExpr(n, [&] { return 0.01 * N01(rng); });
      q.lb += shift;
      q.ub += shift;
      const Eigen::VectorXd Ashift = q.A * shift;
      q.lbA += Ashift;
      q.ubA += Ashift;
      zf += shift;
      // Matrices drift too; the row bounds follow so that the shifted optimum stays feasible.
      test::RandomQp qm = q;
      const Eigen::MatrixXd dA =
          1e-3 * Eigen::MatrixXd::NullaryExpr(m, n, [&] { return N01(rng); });
      qm.A += dA;
      const Eigen::VectorXd dAz = dA * zf;
      qm.lbA += dAz;
      qm.ubA += dAz;
      Eigen::MatrixXd E = 1e-3 * Eigen::MatrixXd::NullaryExpr(n, n, [&] { return N01(rng); });
      qm.H += E * E.transpose();

      ActiveSetQp<> cold(n, m), cold_m(n, m);
      ASSERT_EQ(cold.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA), QpStatus::Optimal);
      ASSERT_EQ(cold_m.solve(qm.H, qm.h, qm.A, qm.lb, qm.ub, qm.lbA, qm.ubA), QpStatus::Optimal);
      ASSERT_EQ(hot.solveHot(q.h, q.lb, q.ub, q.lbA, q.ubA), QpStatus::Optimal);
      ASSERT_EQ(warm.solve(qm.H, qm.h, qm.A, qm.lb, qm.ub, qm.lbA, qm.ubA), QpStatus::Optimal);
      EXPECT_TRUE(hot.info().factorisation_reused);
      EXPECT_TRUE(warm.info().warm_started);
      EXPECT_LT((hot.primal() - cold.primal()).lpNorm<Eigen::Infinity>(), 1e-8);
      EXPECT_LT((warm.primal() - cold_m.primal()).lpNorm<Eigen::Infinity>(), 1e-8);
      EXPECT_LT(hot.info().maxResidual(), 1e-8);
      cold_iters += cold.info().iterations;
      hot_iters += hot.info().iterations;
      warm_iters += warm.info().iterations;
    }
  }
  std::printf("iterations over 400 QPs: cold %ld, hot %ld, warm %ld\n", cold_iters, hot_iters,
              warm_iters);
  EXPECT_LT(hot_iters * 3, cold_iters);
  EXPECT_LT(warm_iters * 3, cold_iters);
}

TEST(QpWarmStart, UserWorkingSetWarmStartsASolve) {
  std::mt19937 rng(52);
  test::RandomQp q = test::makeRandomQp(rng, 25, 50, 0.8);
  ActiveSetQp<> a(25, 50), b(25, 50);
  ASSERT_EQ(a.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA), QpStatus::Optimal);
  ASSERT_TRUE(b.setWorkingSet(a.workingSet()));
  ASSERT_EQ(b.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA), QpStatus::Optimal);
  EXPECT_EQ(b.info().iterations, 0);
  EXPECT_LT((a.primal() - b.primal()).lpNorm<Eigen::Infinity>(), 1e-10);
  // A wrong working set (everything lower-active) is repaired, not trusted.
  Eigen::VectorXi all = Eigen::VectorXi::Constant(75, -1);
  ASSERT_TRUE(b.setWorkingSet(all));
  ASSERT_EQ(b.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA), QpStatus::Optimal);
  EXPECT_LT((a.primal() - b.primal()).lpNorm<Eigen::Infinity>(), 1e-8);
  b.resetWorkingSet();
  ASSERT_EQ(b.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA), QpStatus::Optimal);
  EXPECT_FALSE(b.info().warm_started);
  EXPECT_EQ(b.info().iterations, a.info().iterations);
}

// A hot start re-reads the kind of every entry of the working set from the new bounds
// (sanitiseWorkingSet): an inactive bound or row whose two bounds became equal is an equality, a
// working-set entry whose side became infinite leaves the set, a former equality whose bounds
// parted is an inequality again. Both screening paths are covered: problems without equalities
// and zero rows (only the working set's codes are read) and problems with them (every entry's
// bounds are). Each hot solve must match a fresh cold solve of the same problem without a cold
// retry, and report every equality as one (but zero rows, which are never in the set).
TEST(QpWarmStart, AHotStartRereadsTheKindOfEveryEntryFromTheNewBounds) {
  std::mt19937 rng(53);
  std::uniform_int_distribution<int> pick(0, 1 << 20);
  int solved = 0, plain = 0, changed_kinds = 0;
  double worst = 0.0;
  for (int t = 0; t < 300; ++t) {
    const int n = 8 + t % 30, m = 2 * n;
    test::RandomQp q = test::makeRandomQp(rng, n, m, 0.6, false, t % 2 == 1);
    if (t % 3 == 0) {  // no equalities: the screening of the working set's codes only
      for (int i = 0; i < n; ++i)
        if (q.lb(i) == q.ub(i)) q.ub(i) += 1.0;
      for (int i = 0; i < m; ++i)
        if (q.lbA(i) == q.ubA(i)) q.ubA(i) += 1.0;
    }
    ActiveSetQp<> hot(n, m);
    if (hot.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA) != QpStatus::Optimal) continue;
    const Eigen::VectorXi ws = hot.workingSet();
    Eigen::VectorXd lb = q.lb, ub = q.ub, lbA = q.lbA, ubA = q.ubA;
    for (int k = 0; k < 4; ++k) {
      int c = pick(rng) % (n + m);
      if (k % 2 == 0)  // half the changes on the working set
        for (int s = 0; s < n + m && ws(c) == 0; ++s) c = (c + 1) % (n + m);
      double& lo = c < n ? lb(c) : lbA(c - n);
      double& hi = c < n ? ub(c) : ubA(c - n);
      switch (t % 3 == 0 ? 1 : pick(rng) % 3) {  // no new equalities where there were none
        case 0:                                  // an equality at the current value of the entry
          lo = hi = c < n ? hot.primal()(c) : (q.A.row(c - n) * hot.primal())(0);
          break;
        case 1:  // the active side becomes infinite
          if (ws(c) == ActiveSetQp<>::kLower) lo = -test::kInf;
          if (ws(c) == ActiveSetQp<>::kUpper) hi = test::kInf;
          break;
        default:  // an equality parts
          if (lo == hi) hi += 0.5;
          break;
      }
    }
    const QpStatus st = hot.solveHot(q.h, lb, ub, lbA, ubA);
    ActiveSetQp<> cold(n, m);
    const QpStatus ref = cold.solve(q.H, q.h, q.A, lb, ub, lbA, ubA);
    ASSERT_EQ(st, ref) << "problem " << t;
    if (ref != QpStatus::Optimal) continue;
    ++solved;
    // Read right the first time: no cold retry, and every equality is one in the working set.
    EXPECT_FALSE(hot.info().retried_cold) << "problem " << t;
    for (int c = 0; c < n + m; ++c) {
      const bool equal =
          c < n ? lb(c) == ub(c) : lbA(c - n) == ubA(c - n) && q.A.row(c - n).squaredNorm() > 0;
      if (equal) {
        EXPECT_EQ(hot.workingSet()(c), ActiveSetQp<>::kEquality) << t << " " << c;
      }
    }
    const bool no_equalities = (ub - lb).minCoeff() > 0 && (ubA - lbA).minCoeff() > 0;
    plain += no_equalities ? 1 : 0;
    for (int c = 0; c < n + m; ++c) changed_kinds += hot.workingSet()(c) != ws(c) ? 1 : 0;
    const double err = std::abs(hot.info().objective - cold.info().objective) /
                       std::max(1.0, std::abs(cold.info().objective));
    worst = std::max(worst, err);
    EXPECT_LT(err, 1e-9) << "problem " << t;
    EXPECT_LT(hot.info().primal_feasibility, 1e-8) << "problem " << t;
  }
  EXPECT_GT(solved, 250);
  EXPECT_GT(plain, 50);
  EXPECT_GT(solved - plain, 50);
  EXPECT_GT(changed_kinds, 300);
  std::printf(
      "hot starts with changed bound kinds: %d solved (%d without equalities), %d entries "
      "changed kind, worst objective difference %.1e\n",
      solved, plain, changed_kinds, worst);
}

// The softened QP of an infeasible-FoV start (128 variables, 252 rows; written by writeQp from
// the closed loop of BadInput's infeasible start, session 5) with the working set it was warm
// started from: the iterations end at a point with primal and complementarity residuals of
// ~7e-6, which the certificate rejects (NumericalFailure), while a cold start solves it to
// 3e-11. A warm start must not fail where a cold one succeeds: the solver retries cold.
TEST(QpWarmStart, AWarmStartThatBreaksDownIsRetriedCold) {
  QpData d;
  std::string error;
  ASSERT_TRUE(readQp(std::string(PNMPC_QP_TEST_DATA) + "/warm_start_breakdown.qp", d, &error))
      << error;
  std::ifstream f(std::string(PNMPC_QP_TEST_DATA) + "/warm_start_breakdown.ws");
  Eigen::VectorXi ws(d.H.rows() + d.A.rows());
  for (int i = 0; i < ws.size(); ++i) ASSERT_TRUE(static_cast<bool>(f >> ws(i)));
  const int n = int(d.H.rows()), m = int(d.A.rows());
  ActiveSetQp<> cold(n, m);
  ASSERT_EQ(cold.solve(d.H, d.g, d.A, d.lb, d.ub, d.lbA, d.ubA), QpStatus::Optimal);
  // The retry shares the cap with the failed start (435 + 647 changes here): bounded time first.
  ActiveSetQp<> capped(n, m);
  ASSERT_TRUE(capped.setWorkingSet(ws));
  const QpStatus capped_status = capped.solve(d.H, d.g, d.A, d.lb, d.ub, d.lbA, d.ubA);
  EXPECT_LE(capped.info().iterations, capped.settings().max_iterations);
  if (capped.info().retried_cold) {
    EXPECT_TRUE(capped_status == QpStatus::Optimal || capped_status == QpStatus::IterationLimit)
        << toString(capped_status);
  }
  ActiveSetQp<> warm(n, m);
  warm.settings().max_iterations = 3000;
  ASSERT_TRUE(warm.setWorkingSet(ws));
  ASSERT_EQ(warm.solve(d.H, d.g, d.A, d.lb, d.ub, d.lbA, d.ubA), QpStatus::Optimal);
  EXPECT_TRUE(warm.info().warm_started);
  EXPECT_LT(warm.info().maxResidual(), 1e-8);
  EXPECT_NEAR(warm.info().objective, cold.info().objective, 1e-9 * std::abs(cold.info().objective));
  EXPECT_LE(warm.info().iterations, warm.settings().max_iterations) << "one cap for both starts";
  // Without the retry the warm start reports the breakdown; it never returns Optimal at the
  // rejected point.
  ActiveSetQp<> no_retry(n, m);
  no_retry.settings().retry_cold = false;
  no_retry.settings().max_iterations = 3000;
  ASSERT_TRUE(no_retry.setWorkingSet(ws));
  const QpStatus st = no_retry.solve(d.H, d.g, d.A, d.lb, d.ub, d.lbA, d.ubA);
  if (st == QpStatus::Optimal) {
    EXPECT_LT(no_retry.info().maxResidual(), 1e-6);
  }
  EXPECT_FALSE(no_retry.info().retried_cold);
  EXPECT_EQ(warm.info().retried_cold, st != QpStatus::Optimal);
}

TEST(QpWarmStart, Ts2msSequenceHotAndWarmMatchUrefWithFewerIterations) {
  const std::string dir = std::string(PNMPC_SHARED_DIR) + "/qpseq/ts2ms";
  QpSequence seq;
  std::string error;
  if (!readQpSequence(dir, seq, &error)) GTEST_SKIP() << "QP sequence not available: " << error;
  const int n = int(seq.H.rows()), m = int(seq.A.rows());
  auto hot = std::make_unique<ActiveSetQp<>>(n, m);
  auto warm = std::make_unique<ActiveSetQp<>>(n, m);
  auto cold = std::make_unique<ActiveSetQp<>>(n, m);
  long it_hot = 0, it_warm = 0, it_cold = 0;
  double worst = 0;
  for (std::size_t i = 0; i < seq.qps.size(); ++i) {
    const SequenceQp& q = seq.qps[i];
    cold->resetWorkingSet();
    ASSERT_EQ(cold->solve(seq.H, q.g, seq.A, seq.lb, seq.ub, q.lbA, q.ubA), QpStatus::Optimal);
    ASSERT_EQ(warm->solve(seq.H, q.g, seq.A, seq.lb, seq.ub, q.lbA, q.ubA), QpStatus::Optimal);
    const QpStatus st = i == 0 ? hot->solve(seq.H, q.g, seq.A, seq.lb, seq.ub, q.lbA, q.ubA)
                               : hot->solveHot(q.g, seq.lb, seq.ub, q.lbA, q.ubA);
    ASSERT_EQ(st, QpStatus::Optimal) << "QP " << i;
    const double scale = std::max(1.0, q.Uref.lpNorm<Eigen::Infinity>());
    for (const auto* s : {hot.get(), warm.get(), cold.get()}) {
      const double err = (s->primal() - q.Uref).lpNorm<Eigen::Infinity>() / scale;
      worst = std::max(worst, err);
      EXPECT_LT(err, 1e-6) << "QP " << i;
      EXPECT_NEAR(s->info().objective, q.objref, 1e-6 * std::max(1.0, std::abs(q.objref)));
    }
    // Duals against Yref (bounds first, then rows), relative to the largest dual.
    if (q.Yref.size() == n + m) {
      const double ys = std::max(1.0, q.Yref.lpNorm<Eigen::Infinity>());
      EXPECT_LT((hot->dualBounds() - q.Yref.head(n)).lpNorm<Eigen::Infinity>() / ys, 1e-6);
      EXPECT_LT((hot->dualRows() - q.Yref.tail(m)).lpNorm<Eigen::Infinity>() / ys, 1e-6);
    }
    it_hot += hot->info().iterations;
    it_warm += warm->info().iterations;
    it_cold += cold->info().iterations;
  }
  std::printf("ts2ms: iterations cold %ld, warm %ld, hot %ld; worst error %.2e\n", it_cold, it_warm,
              it_hot, worst);
  EXPECT_LT(it_hot * 2, it_cold);
  EXPECT_LT(it_warm * 2, it_cold);
}

}  // namespace
}  // namespace pnmpc::qp
