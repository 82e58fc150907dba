// solve(), factor() and solveHot() allocate nothing: checked with Eigen's runtime malloc guard and
// with a counter of every call into malloc, for dynamic and fixed sizes.
#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include <memory>
#include <random>

#include "pnmpc/core/qp/active_set.hpp"
#include "qp/qp_test_util.hpp"
#include "support/alloc_counter.hpp"

namespace pnmpc::qp {
namespace {

template <typename Solver, typename Data>
void expectNoAllocation(Solver& solver, const Data& d, const Data& d2) {
  pnmpc::test::AllocationCounter counter;
  Eigen::internal::set_is_malloc_allowed(false);
  const QpStatus a = solver.solve(d.H, d.h, d.A, d.lb, d.ub, d.lbA, d.ubA);         // cold
  const QpStatus b = solver.solve(d2.H, d2.h, d2.A, d2.lb, d2.ub, d2.lbA, d2.ubA);  // warm
  const QpStatus c = solver.solveHot(0.5 * d2.h, d2.lb, d2.ub, d2.lbA, d2.ubA);     // hot
  const QpStatus f = solver.factor(d.H, d.h, d.A, d.lb, d.ub, d.lbA, d.ubA);        // factors
  const QpStatus g = solver.solveHot(d.h, d.lb, d.ub, d.lbA, d.ubA);                // from them
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(counter.count(), 0);
  EXPECT_EQ(a, QpStatus::Optimal);
  EXPECT_EQ(b, QpStatus::Optimal);
  EXPECT_EQ(c, QpStatus::Optimal);
  EXPECT_EQ(f, QpStatus::Optimal);
  EXPECT_EQ(g, QpStatus::Optimal);
}

TEST(QpAllocation, TheCounterSeesAnAllocation) {
  if (!pnmpc::test::allocationCountingAvailable()) GTEST_SKIP() << "no malloc counting here";
  pnmpc::test::AllocationCounter counter;
  Eigen::VectorXd v(100);
  v.setZero();
  EXPECT_GT(counter.count(), 0);
  EXPECT_EQ(v.sum(), 0.0);
}

TEST(QpAllocation, DynamicSizeSolveAllocatesNothing) {
  if (!pnmpc::test::allocationCountingAvailable()) GTEST_SKIP() << "no malloc counting here";
  std::mt19937 rng(61);
  for (int t = 0; t < 20; ++t) {
    const int n = 10 + 5 * t, m = 3 * n;
    test::RandomQp d = test::makeRandomQp(rng, n, m, 0.7);
    test::RandomQp d2 = test::makeRandomQp(rng, n, m, 0.7);
    ActiveSetQp<> solver(n, m);
    expectNoAllocation(solver, d, d2);
  }
}

TEST(QpAllocation, FixedSizeSolveAllocatesNothing) {
  if (!pnmpc::test::allocationCountingAvailable()) GTEST_SKIP() << "no malloc counting here";
  constexpr int n = 80, m = 240;  // A above EIGEN_STACK_ALLOCATION_LIMIT: dynamic storage
  using Solver = ActiveSetQp<n, m>;
  std::mt19937 rng(62);
  auto solver = std::make_unique<Solver>();
  for (int t = 0; t < 5; ++t) {
    test::RandomQp r = test::makeRandomQp(rng, n, m, 0.6), r2 = test::makeRandomQp(rng, n, m, 0.6);
    struct Fixed {
      Solver::SquareMatrix H;
      Solver::RowMatrix A;
      Solver::Vector h, lb, ub;
      Solver::RowVector lbA, ubA;
    };
    auto f = std::make_unique<Fixed>(), f2 = std::make_unique<Fixed>();
    for (auto [dst, src] : {std::pair{f.get(), &r}, std::pair{f2.get(), &r2}}) {
      dst->H = src->H;
      dst->A = src->A;
      dst->h = src->h;
      dst->lb = src->lb;
      dst->ub = src->ub;
      dst->lbA = src->lbA;
      dst->ubA = src->ubA;
    }
    expectNoAllocation(*solver, *f, *f2);
  }
}

TEST(QpAllocation, SmallFixedSizeSolverLivesOnTheStack) {
  if (!pnmpc::test::allocationCountingAvailable()) GTEST_SKIP() << "no malloc counting here";
  std::mt19937 rng(63);
  test::RandomQp r = test::makeRandomQp(rng, 6, 10, 0.7);
  Eigen::Matrix<double, 6, 6> H = r.H;
  Eigen::Matrix<double, 10, 6, Eigen::RowMajor> A = r.A;
  Eigen::Matrix<double, 6, 1> h = r.h, lb = r.lb, ub = r.ub;
  Eigen::Matrix<double, 10, 1> lbA = r.lbA, ubA = r.ubA;
  pnmpc::test::AllocationCounter counter;
  Eigen::internal::set_is_malloc_allowed(false);
  ActiveSetQp<6, 10> solver;  // constructed here too: everything is fixed-size
  const QpStatus st = solver.solve(H, h, A, lb, ub, lbA, ubA);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(counter.count(), 0);
  EXPECT_EQ(st, QpStatus::Optimal);
  EXPECT_LT((solver.primal() - r.z).lpNorm<Eigen::Infinity>(), 1e-8);
}

}  // namespace
}  // namespace pnmpc::qp
