// Tests of the generic multiple-shooting core on a non-aerial problem (tests/core/unicycle.hpp):
// condensing against the sparse KKT system, SQP, RTI in closed loop, hot start, softening,
// allocation and bad input. No aircraft header is included anywhere in this file.
//
// Eigen's own checks are on in this translation unit and counted rather than aborting, so the
// allocation test can also use EIGEN_RUNTIME_NO_MALLOC.
#include <atomic>

namespace pnmpc::test {
inline std::atomic<int>& eigenAssertFailures() {
  static std::atomic<int> n{0};
  return n;
}
}  // namespace pnmpc::test
#define EIGEN_RUNTIME_NO_MALLOC
#define eigen_assert(x)                                          \
  do {                                                           \
    if (!(x)) ::pnmpc::test::eigenAssertFailures().fetch_add(1); \
  } while (false)

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "core/unicycle.hpp"
#include "pnmpc/core/rti.hpp"
#include "pnmpc/core/sqp.hpp"
#include "support/alloc_counter.hpp"

namespace pnmpc {
namespace {

constexpr int kN = 20;
using Problem = test::UnicycleProblem<kN>;
static_assert(!Condensing<Problem>::kRowMajorResidual,
              "the unicycle has only the column-major residual members (their path stays tested)");
using State = test::Unicycle::State;
using Input = test::Unicycle::Input;
using Tangent = test::Unicycle::Tangent;
using Param = Problem::Param;

template <class Solver>
void setAllParams(Solver& s, const Param& p) {
  for (int k = 0; k <= kN; ++k) s.setParameter(k, p);
}

// Reference (3, 0) heading 0 at rest; obstacle at (1.5, 0.05) of radius 0.5 on the way.
Param detourParam() { return Problem::param(3.0, 0.0, 0.0, 0.0, 1.5, 0.05, 0.5); }
// Reference (0.5, 0.2), the obstacle far away: after the first steps nothing is active.
Param nearParam() { return Problem::param(0.5, 0.2, 0.0, 0.0, 5.0, 5.0, 0.5); }
// Reference (1.8, 0) just inside an obstacle at (2, 0): the optimum rests on its boundary.
Param blockedParam() { return Problem::param(1.8, 0.0, 0.0, 0.0, 2.0, 0.0, 0.5); }

double maxAbs(const Eigen::VectorXd& v) { return v.lpNorm<Eigen::Infinity>(); }

TEST(CoreModel, ToyDerivativesMatchCentralDifferences) {
  const Problem prob;
  const Rk4<test::Unicycle> rk4(prob.model(), prob.dt(), prob.substeps());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 10; ++trial) {
    const State x = test::Unicycle::makeState(U(rng), U(rng), 3 * U(rng), U(rng));
    const Input u(U(rng), U(rng));
    State xn;
    Rk4<test::Unicycle>::MatrixA A, Afd;
    Rk4<test::Unicycle>::MatrixB B, Bfd;
    rk4.integrate(x, u, xn, A, B);
    const double h = 1e-6;
    for (int j = 0; j < 4; ++j) {
      Tangent d = Tangent::Zero();
      d(j) = h;
      State xp, xm, yp, ym;
      test::Unicycle::retract(x, d, xp);
      test::Unicycle::retract(x, -d, xm);
      rk4.integrate(xp, u, yp);
      rk4.integrate(xm, u, ym);
      Tangent dp, dm;
      test::Unicycle::difference(yp, xn, dp);
      test::Unicycle::difference(ym, xn, dm);
      Afd.col(j) = (dp - dm) / (2 * h);
    }
    for (int j = 0; j < 2; ++j) {
      Input up = u, um = u;
      up(j) += h;
      um(j) -= h;
      State yp, ym;
      rk4.integrate(x, up, yp);
      rk4.integrate(x, um, ym);
      Tangent dp, dm;
      test::Unicycle::difference(yp, xn, dp);
      test::Unicycle::difference(ym, xn, dm);
      Bfd.col(j) = (dp - dm) / (2 * h);
    }
    EXPECT_LT((A - Afd).norm(), 1e-7);
    EXPECT_LT((B - Bfd).norm(), 1e-7);
    // Residual and constraint Jacobians in the tangent space.
    const Param p = detourParam();
    Problem::Vec<7> r, rp, rm;
    Problem::Mat<7, 4> Jx, Jd;
    Problem::Mat<7, 2> Ju, Jt;
    Problem::Vec<2> c, cp, cm, lo, hi;
    Problem::Mat<2, 4> Cx, Cd;
    Problem::Mat<2, 2> Cu, Ct;
    prob.stageResidual(0, x, u, p, r, Jx, Ju);
    prob.stageConstraints(0, x, u, p, c, lo, hi, Cx, Cu);
    for (int j = 0; j < 4; ++j) {
      Tangent d = Tangent::Zero();
      d(j) = h;
      State xp, xm;
      test::Unicycle::retract(x, d, xp);
      test::Unicycle::retract(x, -d, xm);
      prob.stageResidual(0, xp, u, p, rp, Jd, Jt);
      prob.stageResidual(0, xm, u, p, rm, Jd, Jt);
      EXPECT_LT((Jx.col(j) - (rp - rm) / (2 * h)).norm(), 1e-8);
      prob.stageConstraints(0, xp, u, p, cp, lo, hi, Cd, Ct);
      prob.stageConstraints(0, xm, u, p, cm, lo, hi, Cd, Ct);
      EXPECT_LT((Cx.col(j) - (cp - cm) / (2 * h)).norm(), 1e-8);
    }
  }
}

// The SQP's caps (issue 8, bounded time): max_iterations and time_budget_us stop the solve with
// their status, the last accepted iterate stored (finite, and the same as an uncapped solve's
// iterate after as many iterations); bad settings name the field.
TEST(CoreSqp, IterationCapAndTimeBudgetStopTheSolve) {
  const Problem prob;
  const State x0 = test::Unicycle::makeState(0, 0, 0, 0);
  SqpSettings s;
  s.max_iterations = 2;
  SqpSolver<Problem> capped(prob, s);
  setAllParams(capped, detourParam());
  capped.initialize(x0, Input::Zero());
  EXPECT_EQ(capped.solve(x0), SqpStatus::MaxIterations);
  EXPECT_EQ(capped.info().iterations, 2);
  s.max_iterations = 200;
  s.time_budget_us = 1e-3;  // 1 ns: spent by the first iteration, whatever the machine
  SqpSolver<Problem> budget(prob, s);
  setAllParams(budget, detourParam());
  budget.initialize(x0, Input::Zero());
  EXPECT_EQ(budget.solve(x0), SqpStatus::TimeBudget);
  EXPECT_EQ(budget.info().iterations, 1);
  EXPECT_STREQ(toString(budget.info().status), "TimeBudget");
  for (const State& x : budget.states()) EXPECT_TRUE(x.allFinite());
  s.max_iterations = 1;
  SqpSolver<Problem> one(prob, s);
  setAllParams(one, detourParam());
  one.initialize(x0, Input::Zero());
  one.solve(x0);
  for (int k = 0; k <= kN; ++k) EXPECT_EQ(one.states()[k], budget.states()[k]) << k;
  for (const auto& [field, bad] :
       std::vector<std::pair<std::string, SqpSettings>>{{"max_iterations",
                                                         [] {
                                                           SqpSettings b;
                                                           b.max_iterations = 0;
                                                           return b;
                                                         }()},
                                                        {"time_budget_us",
                                                         [] {
                                                           SqpSettings b;
                                                           b.time_budget_us = std::nan("");
                                                           return b;
                                                         }()},
                                                        {"backtrack", [] {
                                                           SqpSettings b;
                                                           b.backtrack = 1.0;
                                                           return b;
                                                         }()}}) {
    try {
      SqpSolver<Problem> bad_solver(prob, bad);
      ADD_FAILURE() << "expected a throw for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
}

// The core solves a non-aerial problem: the SQP converges with the obstacle active.
TEST(CoreGeneric, SqpSolvesUnicycleAroundObstacle) {
  const Problem prob;
  SqpSolver<Problem> sqp(prob);
  setAllParams(sqp, detourParam());
  const State x0 = test::Unicycle::makeState(0, 0, 0, 0);
  sqp.initialize(x0, Input::Zero());
  const SqpStatus st = sqp.solve(x0);
  const SqpInfo& in = sqp.info();
  ASSERT_EQ(st, SqpStatus::Converged)
      << in.iterations << " stat " << in.stationarity << " feas " << in.feasibility << " comp "
      << in.complementarity << " step " << in.last_step << " mu " << in.penalty << " f "
      << in.objective;
  EXPECT_LT(sqp.info().stationarity, 1e-8);
  EXPECT_LT(sqp.info().feasibility, 1e-10);
  double min_clearance = 1e9, max_lateral = 0.0;
  for (int k = 1; k <= kN; ++k) {
    const State& x = sqp.states()[k];
    min_clearance = std::min(min_clearance, std::hypot(x(0) - 1.5, x(1) - 0.05) - 0.5);
    max_lateral = std::max(max_lateral, std::abs(x(1)));
    EXPECT_LE(std::abs(x(4)), 1.0 + 1e-9);
  }
  EXPECT_GT(min_clearance, -1e-9);
  EXPECT_LT(min_clearance, 1e-6) << "the obstacle should be active";
  EXPECT_GT(max_lateral, 0.01) << "the offset obstacle pushes the path sideways";
}

// Drives an RTI loop for `steps` samples on the exact plant; returns the final plant state.
// With noise > 0 the plant state gets fixed-seed Gaussian noise on position and speed, so
// that the measurement differs from the prediction.
State closedLoop(RtiSolver<Problem>& rti, const Problem& prob, State x, int steps,
                 int* qp_iterations = nullptr, int* failures = nullptr, double noise = 0.0) {
  const Rk4<test::Unicycle> plant(prob.model(), prob.dt(), prob.substeps());
  std::mt19937 rng(17);
  std::normal_distribution<double> n01(0.0, 1.0);
  for (int i = 0; i < steps; ++i) {
    rti.prepare();
    Input u;
    const Status st = rti.feedback(x, u);
    if (qp_iterations) *qp_iterations += rti.info().qp_iterations;
    if (failures && !planUpdated(st)) {
      ++*failures;
      std::printf("step %d: %s (QP %s, softened %d, iters %d)\n", i, toString(st),
                  qp::toString(rti.info().qp_status), rti.info().softened,
                  rti.info().qp_iterations);
    }
    State xn;
    plant.integrate(x, u, xn);
    x = xn;
    if (noise > 0.0) {
      x(0) += noise * n01(rng);
      x(1) += noise * n01(rng);
      x(4) += noise * n01(rng);
    }
  }
  return x;
}

struct SparseKktResult {
  double du_error = 0.0, dx_error = 0.0;
  double y_error = 0.0;  ///< the solver's multipliers of the working set against the KKT system's
  int wrong_signs = 0;   ///< KKT multipliers of the wrong sign (y < 0 at a lower side, > 0 upper)
  int active_rows = 0, active_bounds = 0;
  double max_gap = 0.0;
};

// Solves the sparse (uncondensed) equality-constrained QP of the linearisation at (xs, us) with
// the QP's final working set imposed, and compares with the solver's step and multipliers (the
// QP's convention: H du + h = sum of y a over the active entries, so y = -lambda of the KKT
// system [H E'; E 0] [z; lambda] = [-g; e]).
SparseKktResult compareWithSparseKkt(const Problem& prob, const std::vector<State>& xs,
                                     const std::vector<Input>& us, const Param& p, const State& x0,
                                     const RtiSolver<Problem>& rti) {
  constexpr int nx = 4, nu = 2, nw = (kN + 1) * nx + kN * nu;
  const auto idx = [](int k) { return k * nx; };
  const auto idu = [](int k) { return (kN + 1) * nx + k * nu; };
  const Rk4<test::Unicycle> rk4(prob.model(), prob.dt(), prob.substeps());
  Eigen::MatrixXd Hs = Eigen::MatrixXd::Zero(nw, nw);
  Eigen::VectorXd gs = Eigen::VectorXd::Zero(nw);
  std::vector<Eigen::RowVectorXd> E;
  std::vector<double> e;
  SparseKktResult res;
  // Initial state and dynamics.
  Tangent dx0;
  test::Unicycle::difference(x0, xs[0], dx0);
  for (int i = 0; i < nx; ++i) {
    Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(nw);
    row(idx(0) + i) = 1.0;
    E.push_back(row);
    e.push_back(dx0(i));
  }
  for (int k = 0; k < kN; ++k) {
    State xn;
    Rk4<test::Unicycle>::MatrixA A;
    Rk4<test::Unicycle>::MatrixB B;
    rk4.integrate(xs[k], us[k], xn, A, B);
    Tangent d;
    test::Unicycle::difference(xn, xs[k + 1], d);
    res.max_gap = std::max(res.max_gap, d.lpNorm<Eigen::Infinity>());
    for (int i = 0; i < nx; ++i) {
      Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(nw);
      row(idx(k + 1) + i) = 1.0;
      row.segment(idx(k), nx) = -A.row(i);
      row.segment(idu(k), nu) = -B.row(i);
      E.push_back(row);
      e.push_back(d(i));
    }
    Problem::Vec<7> r, w;
    Problem::Mat<7, 4> Jx;
    Problem::Mat<7, 2> Ju;
    prob.stageResidual(k, xs[k], us[k], p, r, Jx, Ju);
    prob.stageWeights(k, w);
    Eigen::Matrix<double, 7, 6> J;
    J << Jx, Ju;
    const Eigen::Matrix<double, 6, 6> Hk = J.transpose() * w.asDiagonal() * J;
    const Eigen::Matrix<double, 6, 1> gk = J.transpose() * w.asDiagonal() * r;
    Hs.block(idx(k), idx(k), nx, nx) += Hk.topLeftCorner(nx, nx);
    Hs.block(idu(k), idu(k), nu, nu) += Hk.bottomRightCorner(nu, nu);
    Hs.block(idu(k), idx(k), nu, nx) += Hk.bottomLeftCorner(nu, nx);
    Hs.block(idx(k), idu(k), nx, nu) += Hk.topRightCorner(nx, nu);
    gs.segment(idx(k), nx) += gk.head(nx);
    gs.segment(idu(k), nu) += gk.tail(nu);
  }
  {
    Problem::Vec<5> r, w;
    Problem::Mat<5, 4> Jx;
    prob.terminalResidual(xs[kN], p, r, Jx);
    prob.terminalWeights(w);
    Hs.block(idx(kN), idx(kN), nx, nx) += Jx.transpose() * w.asDiagonal() * Jx;
    gs.segment(idx(kN), nx) += Jx.transpose() * w.asDiagonal() * r;
  }
  // The working set of the QP, imposed as equalities.
  const auto& ws = rti.core().qp().workingSet();
  constexpr int nv = kN * nu;
  std::vector<int> entry;  // per imposed entry: its QP index (bounds, then nv + row)
  for (int j = 0; j < nv; ++j) {
    if (ws(j) == 0) continue;
    const int k = j / nu, i = j % nu;
    Input lo, hi;
    prob.inputBounds(k, lo, hi);
    Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(nw);
    row(idu(k) + i) = 1.0;
    E.push_back(row);
    e.push_back((ws(j) < 0 ? lo(i) : hi(i)) - us[k](i));
    entry.push_back(j);
    ++res.active_bounds;
  }
  for (int g = 0; g < kN * 2 + 1; ++g) {
    const int code = ws(nv + g);
    if (code == 0) continue;
    Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(nw);
    double rhs = 0.0;
    if (g < kN * 2) {
      const int k = g / 2, i = g % 2;
      Problem::Vec<2> c, lo, hi;
      Problem::Mat<2, 4> Cx;
      Problem::Mat<2, 2> Cu;
      prob.stageConstraints(k, xs[k], us[k], p, c, lo, hi, Cx, Cu);
      row.segment(idx(k), nx) = Cx.row(i);
      row.segment(idu(k), nu) = Cu.row(i);
      rhs = (code < 0 ? lo(i) : hi(i)) - c(i);
    } else {
      Problem::Vec<1> c, lo, hi;
      Problem::Mat<1, 4> Cx;
      prob.terminalConstraints(xs[kN], p, c, lo, hi, Cx);
      row.segment(idx(kN), nx) = Cx.row(0);
      rhs = (code < 0 ? lo(0) : hi(0)) - c(0);
    }
    E.push_back(row);
    e.push_back(rhs);
    entry.push_back(nv + g);
    ++res.active_rows;
  }
  const int m = static_cast<int>(E.size());
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(nw + m, nw + m);
  Eigen::VectorXd rhs(nw + m);
  K.topLeftCorner(nw, nw) = Hs;
  for (int i = 0; i < m; ++i) {
    K.block(nw + i, 0, 1, nw) = E[i];
    K.block(0, nw + i, nw, 1) = E[i].transpose();
    rhs(nw + i) = e[i];
  }
  rhs.head(nw) = -gs;
  const Eigen::VectorXd sol = K.fullPivLu().solve(rhs);
  for (int k = 0; k < kN; ++k)
    res.du_error = std::max(
        res.du_error,
        (sol.segment(idu(k), nu) - rti.core().du().segment(k * nu, nu)).lpNorm<Eigen::Infinity>());
  for (int k = 0; k <= kN; ++k)
    res.dx_error = std::max(
        res.dx_error, (sol.segment(idx(k), nx) - rti.core().dx()[k]).lpNorm<Eigen::Infinity>());
  const int first = m - static_cast<int>(entry.size());  // after x_0 and the dynamics
  for (std::size_t i = 0; i < entry.size(); ++i) {
    const int c = entry[i];
    const double y = -sol(nw + first + static_cast<int>(i));
    const double y_solver = c < nv ? rti.core().boundDuals()(c) : rti.core().rowDuals()(c - nv);
    res.y_error = std::max(res.y_error, std::abs(y - y_solver) / std::max(1.0, std::abs(y)));
    if ((ws(c) == -1 && y < 0.0) || (ws(c) == 1 && y > 0.0)) ++res.wrong_signs;
  }
  return res;
}

TEST(CoreCondensing, StepEqualsSparseKktSolution) {
  const Problem prob;
  RtiSettings s;
  s.shift = ShiftStrategy::DuplicateLast;  // leaves gaps in the shifted plan
  s.riccati_shortcut = false;              // the condensed QP's step (CoreRiccati: the other)
  RtiSolver<Problem> rti(prob, s);
  setAllParams(rti, detourParam());
  State x = test::Unicycle::makeState(0, 0, 0, 0);
  rti.initialize(x, Input(0.5, 0.0));
  x = closedLoop(rti, prob, x, 9);
  ASSERT_EQ(rti.prepare(), Status::Solved);
  const std::vector<State> xs = rti.states();
  const std::vector<Input> us = rti.inputs();
  State x0 = x;
  x0(0) += 0.02;
  x0(4) -= 0.05;
  Input u;
  ASSERT_EQ(rti.feedback(x0, u), Status::Solved);
  const SparseKktResult r = compareWithSparseKkt(prob, xs, us, detourParam(), x0, rti);
  EXPECT_GT(r.active_rows, 0) << "the comparison should include active rows";
  EXPECT_GT(r.max_gap, 1e-6) << "the comparison should include shooting gaps";
  EXPECT_LT(r.du_error, 1e-9);
  EXPECT_LT(r.dx_error, 1e-9);
  EXPECT_LT(r.y_error, 1e-8);
  EXPECT_EQ(r.wrong_signs, 0);
  std::printf(
      "condensed vs sparse KKT: du %.2e dx %.2e multipliers %.2e (%d rows, %d bounds active, gap "
      "%.2e)\n",
      r.du_error, r.dx_error, r.y_error, r.active_rows, r.active_bounds, r.max_gap);
}

TEST(CoreCondensing, UnreachableInitialRowsAreDropped) {
  const Problem prob;
  RtiSolver<Problem> rti(prob);
  setAllParams(rti, detourParam());
  rti.initialize(test::Unicycle::makeState(0, 0, 0, 0), Input::Zero());
  ASSERT_EQ(rti.prepare(), Status::Solved);
  // Both rows of c_0 depend on x_0 only; every later row reaches some input.
  EXPECT_EQ(rti.info().dropped_rows, 2);
  const auto& cond = rti.core().condensing();
  EXPECT_EQ(cond.row_dropped(0), 1);
  EXPECT_EQ(cond.row_dropped(1), 1);
  EXPECT_EQ(cond.row_length(0), 0);
  EXPECT_EQ(cond.row_length(1), 0);
  for (int g = 2; g < 2 * kN + 1; ++g) {
    EXPECT_EQ(cond.row_dropped(g), 0) << g;
    EXPECT_NEAR(cond.A.row(g).norm(), 1.0, 1e-12) << "rows are scaled to unit norm";
    const int len = cond.row_length(g);
    ASSERT_GT(len, 0) << g;
    EXPECT_TRUE(cond.A.row(g).tail(cond.A.cols() - len).isZero(0)) << "zero beyond the length";
  }
}

// A constraint row whose entries are finite but whose condensed row overflows in its norm (here
// 1e200 in the obstacle row's Jacobian at one node) cannot be scaled: the condensing fails and
// the step says so. Before session 10 such a row (its norm inf or NaN) was dropped as a zero row
// and the step went on without it.
struct OverflowingRowProblem : Problem {
  int node = 5;  // the node whose obstacle row overflows; -1: none
  void stageConstraints(int k, const State& x, const Input& u, const Param& p, Vec<kNc>& c,
                        Vec<kNc>& lo, Vec<kNc>& hi, Mat<kNc, kNdx>& Cx,
                        Mat<kNc, kNu>& Cu) const noexcept {
    Problem::stageConstraints(k, x, u, p, c, lo, hi, Cx, Cu);
    if (k == node) Cx(0, 0) = Cx(0, 1) = 1e200;
  }
};

TEST(CoreCondensing, ARowWhoseNormOverflowsFailsTheStep) {
  OverflowingRowProblem prob;
  RtiSolver<OverflowingRowProblem> rti(prob);
  for (int k = 0; k <= kN; ++k) rti.setParameter(k, detourParam());
  const State x0 = test::Unicycle::makeState(0, 0, 0, 0);
  rti.initialize(x0, Input(0.5, 0.0));
  EXPECT_EQ(rti.prepare(), Status::LinearizationFailed);
  Input u = Input::Constant(7.0);
  EXPECT_NE(rti.feedback(x0, u), Status::Solved);
  EXPECT_TRUE(u.allFinite());
  prob.node = -1;  // the same problem without the overflow: solved
  EXPECT_EQ(rti.prepare(), Status::Solved);
  EXPECT_EQ(rti.feedback(x0, u), Status::Solved);
  EXPECT_EQ(rti.info().dropped_rows, 2);  // only the two rows of c_0, as without the override
}

// The register-blocked GEMMs of core/kernels.hpp (A B, A B', D + A B', -A B') against Eigen's
// product on every path: row blocks of 2 and 1 packets (AVX-512: 3, 2, 1 and a half packet) with
// scalar remainder rows, column blocks of 6 (AVX-512: 8) with 1-5 (1-7) remainder columns, k = 0
// and k up to 140, leading dimensions above the row count, and both accumulate modes.
TEST(CoreKernels, GemmMatchesEigenOnEveryBlockShape) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> dm(1, 45), dn(1, 21), dk(0, 140), pad(0, 3), coin(0, 1);
  double worst = 0.0;
  int cases = 0;
  for (int t = 0; t < 600; ++t) {
    const int m = dm(rng), n = dn(rng), k = t % 10 == 0 ? 0 : dk(rng);
    const int ldc = m + pad(rng);
    const bool accumulate = coin(rng) == 1;
    const Eigen::MatrixXd B = Eigen::MatrixXd::Random(k + pad(rng) + 1, n);
    const Eigen::MatrixXd C0 = Eigen::MatrixXd::Random(ldc, n);
    // C = [C +] A B with A of m x k stored in lda >= m rows.
    const Eigen::MatrixXd A = Eigen::MatrixXd::Random(m + pad(rng), std::max(k, 1));
    Eigen::MatrixXd C = C0;
    detail::gemmNN(m, n, k, A.data(), int(A.rows()), B.data(), int(B.rows()), C.data(), ldc,
                   accumulate);
    Eigen::MatrixXd ref = C0;
    if (!accumulate) ref.topRows(m).setZero();
    ref.topRows(m) += A.topLeftCorner(m, k) * B.topRows(k);
    worst = std::max(worst, (C - ref).cwiseAbs().maxCoeff());
    // C = [C +] A B' with B' of n x k stored in ldb >= n rows.
    const Eigen::MatrixXd Bt = Eigen::MatrixXd::Random(n + pad(rng), std::max(k, 1));
    C = C0;
    detail::gemmNT(m, n, k, A.data(), int(A.rows()), Bt.data(), int(Bt.rows()), C.data(), ldc,
                   accumulate);
    ref = C0;
    if (!accumulate) ref.topRows(m).setZero();
    ref.topRows(m) += A.topLeftCorner(m, k) * Bt.topLeftCorner(n, k).transpose();
    worst = std::max(worst, (C - ref).cwiseAbs().maxCoeff());
    // C = D + A B' from another matrix D (the condensing's K = Z + ...): D is only read.
    const Eigen::MatrixXd D = Eigen::MatrixXd::Random(ldc, n);
    C = C0;
    detail::gemmNTAdd(m, n, k, A.data(), int(A.rows()), Bt.data(), int(Bt.rows()), D.data(),
                      C.data(), ldc);
    ref = C0;
    ref.topRows(m) = D.topRows(m) + A.topLeftCorner(m, k) * Bt.topLeftCorner(n, k).transpose();
    worst = std::max(worst, (C - ref).cwiseAbs().maxCoeff());
    // C -= A B' (the Cholesky's panel update).
    C = C0;
    detail::gemmNTSub(m, n, k, A.data(), int(A.rows()), Bt.data(), int(Bt.rows()), C.data(), ldc);
    ref = C0;
    ref.topRows(m) -= A.topLeftCorner(m, k) * Bt.topLeftCorner(n, k).transpose();
    worst = std::max(worst, (C - ref).cwiseAbs().maxCoeff());
    cases += 4;
  }
  EXPECT_LT(worst, 1e-12) << "rows below m (padding) must be untouched, the rest as Eigen's";
  std::printf("GEMM kernels: %d cases, worst difference from Eigen %.1e\n", cases, worst);
}

// The packet GEMVs of core/kernels.hpp against Eigen's product: row counts over 4 packets and
// every remainder (3, 2, 1 packets, half packet, scalar rows), odd and even k (the two
// accumulator sets), k = 0 and k below a packet, leading dimensions above the row count. They
// accumulate into y, and leave the entries past m alone.
TEST(CoreKernels, GemvMatchesEigenOnEveryBlockShape) {
  std::mt19937 rng(12);
  std::uniform_int_distribution<int> dm(1, 45), dk(0, 40), pad(0, 3);
  double worst = 0.0;
  int cases = 0;
  for (int t = 0; t < 800; ++t) {
    const int m = dm(rng), k = t % 10 == 0 ? 0 : dk(rng);
    const Eigen::VectorXd x = Eigen::VectorXd::Random(std::max(k, 1));
    const Eigen::VectorXd y0 = Eigen::VectorXd::Random(m + 3);
    // y += A x with A of m x k stored in lda >= m rows.
    const Eigen::MatrixXd A = Eigen::MatrixXd::Random(m + pad(rng), std::max(k, 1));
    Eigen::VectorXd y = y0;
    detail::gemvN(m, k, A.data(), int(A.rows()), x.data(), y.data());
    Eigen::VectorXd ref = y0;
    ref.head(m) += A.topLeftCorner(m, k) * x.head(k);
    worst = std::max(worst, (y - ref).cwiseAbs().maxCoeff());
    // y += A' x with A of k x m stored in lda >= k rows.
    const Eigen::MatrixXd At = Eigen::MatrixXd::Random(k + pad(rng) + 1, m);
    y = y0;
    detail::gemvT(m, k, At.data(), int(At.rows()), x.data(), y.data());
    ref = y0;
    ref.head(m) += At.topRows(k).transpose() * x.head(k);
    worst = std::max(worst, (y - ref).cwiseAbs().maxCoeff());
    cases += 2;
  }
  EXPECT_LT(worst, 1e-12) << "entries past m must be untouched, the rest as Eigen's";
  std::printf("GEMV kernels: %d cases, worst difference from Eigen %.1e\n", cases, worst);
}

// detail::gaussNewtonProduct (Z = J'WJ and g = J'Wr with the unit rows taken apart) against
// the dense products, for 26 x 20 and 22 x 16 blocks (the GTMR's stage and terminal shapes):
// unit rows (also in columns no other row reaches), zero rows, columns only unit rows reach (a
// tail, as for the GTMR's inputs, or scattered), no other rows at all, and a NaN, which must
// reach Z. Z is written with a leading dimension of 23 and nothing outside its Cols x Cols block
// may change. A third of the blocks are given row-major (a problem's optional row-major
// residual Jacobian).
template <int Rows, int Cols>
double gaussNewtonWorst(std::mt19937& rng, int* nan_missed) {
  std::uniform_int_distribution<int> kind(0, 4), col(0, Cols - 1), pattern(0, 3);
  std::uniform_real_distribution<double> wd(0.0, 30.0);
  double worst = 0.0;
  for (int t = 0; t < 400; ++t) {
    Eigen::Matrix<double, Rows, Cols> J = Eigen::Matrix<double, Rows, Cols>::Random();
    // Columns no non-unit row touches: none, a tail (prefix kept), or a scattered set.
    Eigen::Matrix<bool, Cols, 1> dead = Eigen::Matrix<bool, Cols, 1>::Constant(false);
    const int p = pattern(rng);
    for (int j = 0; j < Cols; ++j)
      dead(j) = (p == 1 && j >= Cols - 4) || (p == 2 && (j % 3 == 0 || j > Cols - 3)) || p == 3;
    for (int i = 0; i < Rows; ++i) {
      const int k = kind(rng);
      if (k == 0) {  // unit row, possibly in a dead column
        J.row(i).setZero();
        J(i, col(rng)) = 1.0;
      } else if (k == 1) {
        J.row(i).setZero();
      } else {
        for (int j = 0; j < Cols; ++j)
          if (dead(j)) J(i, j) = 0.0;
      }
    }
    const Eigen::Matrix<double, Rows, 1> r = Eigen::Matrix<double, Rows, 1>::Random();
    Eigen::Matrix<double, Rows, 1> w;
    for (int i = 0; i < Rows; ++i) w(i) = wd(rng);
    const bool with_nan = t % 25 == 0;
    if (with_nan) J(t % Rows, col(rng)) = std::numeric_limits<double>::quiet_NaN();
    Eigen::Matrix<double, 23, Cols + 2> Zs = Eigen::Matrix<double, 23, Cols + 2>::Constant(7.0);
    Eigen::Matrix<double, Cols, 1> g = Eigen::Matrix<double, Cols, 1>::Constant(7.0);
    // Every other block with some of its unit rows declared (the scan skipped).
    int declared[Rows];
    for (int i = 0; i < Rows; ++i) {
      int c = -1;
      for (int j = 0; j < Cols && (c == -1 || c >= 0); ++j)
        if (J(i, j) != 0.0) c = (c == -1 && J(i, j) == 1.0) ? j : -2;
      declared[i] = (c >= 0 && (i + t) % 2 == 0) ? c : -1;
    }
    // Every third block row-major (the rows copied, not gathered; scanned by rowStructureT).
    if (t % 3 == 0) {
      const Eigen::Matrix<double, Rows, Cols, Eigen::RowMajor> Jrow = J;
      detail::gaussNewtonProduct<Rows, Cols>(Jrow, w, r, Zs.data(), 23, g.data(),
                                             t % 2 == 1 ? declared : nullptr);
    } else {
      detail::gaussNewtonProduct<Rows, Cols>(J, w, r, Zs.data(), 23, g.data(),
                                             t % 2 == 1 ? declared : nullptr);
    }
    if (with_nan) {
      if (Zs.topLeftCorner(Cols, Cols).allFinite()) ++*nan_missed;
      continue;
    }
    const Eigen::Matrix<double, Cols, Cols> Zref = J.transpose() * w.asDiagonal() * J;
    const Eigen::Matrix<double, Cols, 1> gref = J.transpose() * w.asDiagonal() * r;
    // Relative to the largest entry (Z's reach about 800 here).
    const double scale = std::max({1.0, Zref.cwiseAbs().maxCoeff(), gref.cwiseAbs().maxCoeff()});
    worst = std::max(worst, (Zs.topLeftCorner(Cols, Cols) - Zref).cwiseAbs().maxCoeff() / scale);
    worst = std::max(worst, (g - gref).cwiseAbs().maxCoeff() / scale);
    // Outside the block: untouched.
    if ((Zs.bottomRows(23 - Cols).array() != 7.0).any() || (Zs.rightCols(2).array() != 7.0).any())
      worst = std::numeric_limits<double>::infinity();
  }
  return worst;
}

TEST(CoreCondensing, GaussNewtonProductEqualsTheDenseOne) {
  std::mt19937 rng(21);
  int nan_missed = 0;
  const double worst = std::max(gaussNewtonWorst<26, 20>(rng, &nan_missed),
                                gaussNewtonWorst<22, 16>(rng, &nan_missed));
  EXPECT_LT(worst, 1e-12);
  EXPECT_EQ(nan_missed, 0) << "a NaN in J must make Z non-finite";
  std::printf("J'WJ: 800 blocks, worst relative difference from the dense product %.1e\n", worst);
}

// detail::rowStructure (the condensing's unit-row and reach classification; rowStructureT, the
// same on rows stored as the columns of the transpose) against a scalar reading of each row, on
// blocks of 5, 16 and 26 rows and 5, 16 and 18 columns (packet remainders, whole packets, both)
// with unit rows (1 in one column), rows that are 1 in one column and nonzero elsewhere, -1 or
// 1 + 1e-16 in one column (single-entry rows that are not unit rows), zero rows, zero tails and
// NaNs.
template <int Rows, int Cols, bool Transposed>
int rowStructureMismatches(std::mt19937& rng) {
  std::uniform_int_distribution<int> kind(0, 6), col(0, Cols - 1);
  int mismatches = 0;
  for (int t = 0; t < 300; ++t) {
    Eigen::Matrix<double, Rows, Cols> M = Eigen::Matrix<double, Rows, Cols>::Random();
    for (int i = 0; i < Rows; ++i) {
      const int c = col(rng);
      switch (kind(rng)) {
        case 0:
          M.row(i).setZero();
          M(i, c) = 1.0;
          break;
        case 1:
          M.row(i).setZero();
          break;
        case 2:
          M.row(i).tail(Cols - 1 - c).setZero();
          break;
        case 3:
          M.row(i).setZero();
          M(i, c) = c % 2 == 0 ? -1.0 : 1.0 + 1e-15;
          break;
        case 4:
          M(i, c) = std::numeric_limits<double>::quiet_NaN();
          break;
        case 5:
          M.row(i).tail(Cols - 1 - c).setZero();
          M(i, c) = 1.0;
          break;
        default:
          break;
      }
    }
    int unit[Rows], reach[Rows], single[Rows];
    if (Transposed) {
      const Eigen::Matrix<double, Cols, Rows> Mt = M.transpose();
      detail::rowStructureT<Rows>(Mt.data(), Cols, Cols, unit, reach, single);
    } else {
      detail::rowStructure<Rows>(M.data(), Rows, Cols, unit, reach, single);
    }
    for (int i = 0; i < Rows; ++i) {
      int nz = 0, last = -1, ones = 0;
      for (int j = 0; j < Cols; ++j) {
        if (M(i, j) != 0.0 || std::isnan(M(i, j))) {
          ++nz;
          last = j;
        }
        ones += M(i, j) == 1.0 ? 1 : 0;
      }
      const int want_unit = nz == 1 && ones == 1 ? last : -1;
      const int want_single = nz == 1 ? last : -1;
      mismatches +=
          unit[i] != want_unit || reach[i] != last + 1 || single[i] != want_single ? 1 : 0;
    }
  }
  return mismatches;
}

TEST(CoreKernels, RowStructureFindsUnitRowsAndReach) {
  std::mt19937 rng(12);
  EXPECT_EQ((rowStructureMismatches<5, 16, false>(rng)), 0);
  EXPECT_EQ((rowStructureMismatches<16, 16, false>(rng)), 0);
  EXPECT_EQ((rowStructureMismatches<26, 16, false>(rng)), 0);
  EXPECT_EQ((rowStructureMismatches<26, 5, false>(rng)), 0);
  EXPECT_EQ((rowStructureMismatches<16, 18, false>(rng)), 0);
}

TEST(CoreKernels, TransposedRowStructureFindsUnitRowsAndReach) {
  std::mt19937 rng(13);
  EXPECT_EQ((rowStructureMismatches<5, 16, true>(rng)), 0);
  EXPECT_EQ((rowStructureMismatches<16, 16, true>(rng)), 0);
  EXPECT_EQ((rowStructureMismatches<16, 18, true>(rng)), 0);
  EXPECT_EQ((rowStructureMismatches<26, 5, true>(rng)), 0);
  EXPECT_EQ((rowStructureMismatches<12, 3, true>(rng)), 0);
}

// detail::allFinite on every length up to 70 (packet loops and scalar tail) with one inf, -inf or
// NaN at every position, and on finite data with huge entries (x * 0 is 0 for every finite x).
TEST(CoreKernels, AllFiniteFindsEveryNonFiniteEntry) {
  const double bad[] = {std::numeric_limits<double>::infinity(),
                        -std::numeric_limits<double>::infinity(),
                        std::numeric_limits<double>::quiet_NaN()};
  std::vector<double> x(70);
  int misses = 0;
  for (int n = 0; n <= 70; ++n) {
    for (int i = 0; i < n; ++i)
      x[i] = (i % 2 ? -1.0 : 1.0) * std::ldexp(1.0, (37 * i) % 2000 - 1000);
    if (!detail::allFinite(x.data(), n)) ++misses;
    for (int pos = 0; pos < n; ++pos)
      for (double b : bad) {
        const double keep = x[pos];
        x[pos] = b;
        if (detail::allFinite(x.data(), n)) ++misses;
        x[pos] = keep;
      }
  }
  EXPECT_EQ(misses, 0);
  x.assign(70, std::numeric_limits<double>::max());
  EXPECT_TRUE(detail::allFinite(x.data(), 70));
}

class RtiShift : public ::testing::TestWithParam<ShiftStrategy> {};

TEST_P(RtiShift, ClosedLoopConvergesToSqpOptimum) {
  const Problem prob;
  RtiSettings s;
  s.shift = GetParam();
  RtiSolver<Problem> rti(prob, s);
  setAllParams(rti, blockedParam());
  State x = test::Unicycle::makeState(0, 0, 0, 0);
  rti.initialize(x, Input::Zero());
  int failures = 0;
  x = closedLoop(rti, prob, x, 200, nullptr, &failures);
  EXPECT_EQ(failures, 0);
  EXPECT_NEAR(x(0), 1.5, 1e-4) << "rests on the obstacle boundary";
  // One more RTI step from the settled state, then the SQP optimum from the same state.
  rti.prepare();
  Input u;
  ASSERT_EQ(rti.feedback(x, u), Status::Solved);
  SqpSolver<Problem> sqp(prob);
  setAllParams(sqp, blockedParam());
  sqp.initialize(x, Input::Zero());
  ASSERT_EQ(sqp.solve(x), SqpStatus::Converged);
  double du = 0.0, dxs = 0.0;
  for (int k = 0; k < kN; ++k)
    du = std::max(du, (rti.inputs()[k] - sqp.inputs()[k]).lpNorm<Eigen::Infinity>());
  for (int k = 0; k <= kN; ++k)
    dxs = std::max(dxs, (rti.states()[k] - sqp.states()[k]).lpNorm<Eigen::Infinity>());
  EXPECT_LT(du, 1e-6);
  EXPECT_LT(dxs, 1e-6);
  std::printf("RTI plan vs SQP optimum after 200 steps: inputs %.2e, states %.2e\n", du, dxs);
}

INSTANTIATE_TEST_SUITE_P(Strategies, RtiShift,
                         ::testing::Values(ShiftStrategy::DuplicateLast,
                                           ShiftStrategy::ResimulateLast));

TEST(CoreRti, HotStartUsesFewerQpIterationsThanCold) {
  const Problem prob;
  int iters[3] = {0, 0, 0};
  const QpStart starts[3] = {QpStart::Hot, QpStart::Warm, QpStart::Cold};
  for (int i = 0; i < 3; ++i) {
    RtiSettings s;
    s.qp_start = starts[i];
    s.riccati_shortcut = false;  // every step solves the QP
    RtiSolver<Problem> rti(prob, s);
    setAllParams(rti, detourParam());
    State x = test::Unicycle::makeState(0, 0, 0, 0);
    rti.initialize(x, Input::Zero());
    int failures = 0;
    closedLoop(rti, prob, x, 60, &iters[i], &failures, 0.01);
    EXPECT_EQ(failures, 0);
  }
  std::printf("feedback QP iterations over 60 steps: hot %d, warm %d, cold %d\n", iters[0],
              iters[1], iters[2]);
  EXPECT_LT(iters[0], iters[2]);
  EXPECT_LT(iters[1], iters[2]);
}

// QpStart::Factored: prepare() only factorises (no predictive QP iterations); feedback() makes
// every working-set change and solves the same QP as Hot's feedback (a strictly convex QP: one
// solution), so the two closed loops give the same commands to round-off.
TEST(CoreRti, FactoredStartGivesTheHotStartsCommandsWithOneSolvePerStep) {
  const Problem prob;
  RtiSettings s_hot, s_fac;
  s_hot.qp_start = QpStart::Hot;
  s_fac.qp_start = QpStart::Factored;
  s_hot.riccati_shortcut = s_fac.riccati_shortcut = false;  // every step solves the QP
  RtiSolver<Problem> hot(prob, s_hot), fac(prob, s_fac);
  setAllParams(hot, detourParam());
  setAllParams(fac, detourParam());
  State x = test::Unicycle::makeState(0, 0, 0, 0);
  hot.initialize(x, Input::Zero());
  fac.initialize(x, Input::Zero());
  const Rk4<test::Unicycle> plant(prob.model(), prob.dt(), prob.substeps());
  int hot_prepare = 0, hot_feedback = 0, fac_feedback = 0, fac_changing = 0;
  double worst = 0.0;
  for (int i = 0; i < 80; ++i) {
    ASSERT_EQ(hot.prepare(), Status::Solved);
    ASSERT_EQ(fac.prepare(), Status::Solved);
    EXPECT_EQ(fac.info().prepare_qp_iterations, 0);
    Input u_hot, u_fac;
    ASSERT_EQ(hot.feedback(x, u_hot), Status::Solved) << i;
    ASSERT_EQ(fac.feedback(x, u_fac), Status::Solved) << i;
    EXPECT_TRUE(fac.core().qp().info().factorisation_reused) << i;
    hot_prepare += hot.info().prepare_qp_iterations;
    hot_feedback += hot.info().qp_iterations;
    fac_feedback += fac.info().qp_iterations;
    fac_changing += fac.info().qp_iterations > 0 ? 1 : 0;
    worst = std::max(worst, (u_hot - u_fac).lpNorm<Eigen::Infinity>());
    State xn;
    plant.integrate(x, u_hot, xn);  // both follow the same plant state
    x = xn;
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_GT(fac_changing, 3);  // the working set changes in the factored feedback
  std::printf(
      "QP iterations over 80 steps: hot %d in prepare + %d in feedback, factored %d in "
      "feedback (%d steps with changes); commands within %.1e\n",
      hot_prepare, hot_feedback, fac_feedback, fac_changing, worst);
}

// The Riccati shortcut (RtiSettings::riccati_shortcut): after a step of the hard QP (or a
// Riccati step), prepare() runs the Riccati recursion with the responses to that step's working
// set, and feedback() keeps its step when it satisfies the QP's KKT conditions, after at most
// RtiSettings::riccati_max_changes working-set changes (after a QP step with more changes than
// that, prepare() condenses: the next step likely changes as many). To a near reference (nothing
// active after the first steps), then on the detour (input bounds and obstacle rows active, up to
// 20 of them), the closed loop gives the commands of the solver that condenses every step, through
// Riccati steps (with nothing active, with a working set held, with changes made) and fallbacks
// alike; so does a solver that holds at most 8 entries (riccati_max_rows) and condenses past them.
// Each Riccati step checked solves the sparse KKT system of the linearisation with the working set
// it ended with, multipliers included and of the right signs (its certificate), shooting gaps
// included (DuplicateLast leaves them).
TEST(CoreRiccati, StepsAreTheQpSolutionAndTheClosedLoopTheCondensedOne) {
  const Problem prob;
  RtiSettings s_ric, s_cond;
  s_ric.shift = s_cond.shift = ShiftStrategy::DuplicateLast;
  s_cond.riccati_shortcut = false;
  RtiSettings s_small = s_ric;
  constexpr int kSmall = 8;
  s_small.riccati_max_rows = kSmall;
  RtiSolver<Problem> ric(prob, s_ric), cond(prob, s_cond), small(prob, s_small);
  setAllParams(ric, nearParam());
  setAllParams(cond, nearParam());
  setAllParams(small, nearParam());
  State x = test::Unicycle::makeState(0, 0, 0, 0);
  ric.initialize(x, Input::Zero());
  cond.initialize(x, Input::Zero());
  small.initialize(x, Input::Zero());
  const Rk4<test::Unicycle> plant(prob.model(), prob.dt(), prob.substeps());
  int riccati = 0, held = 0, changed = 0, fallback = 0, active = 0, declined = 0, largest = 0;
  int checked_free = 0, checked_held = 0, last_ws = 0, last_ws_small = 0, unsettled = 0;
  int kinds[kNumStepKinds] = {};
  bool last_unsettled = false, last_small_candidate = false;
  double worst_u = 0.0, worst_kkt = 0.0, worst_y = 0.0, gap = 0.0;
  for (int i = 0; i < 120; ++i) {
    if (i == 60) {
      setAllParams(ric, detourParam());
      setAllParams(cond, detourParam());
      setAllParams(small, detourParam());
    }
    const Param& param = i < 60 ? nearParam() : detourParam();
    ASSERT_EQ(ric.prepare(), Status::Solved) << i;
    ASSERT_EQ(cond.prepare(), Status::Solved) << i;
    ASSERT_EQ(small.prepare(), Status::Solved) << i;
    EXPECT_FALSE(cond.info().prepare_riccati);
    EXPECT_EQ(cond.info().riccati_decline, RiccatiDecline::Off);
    if (ric.info().prepare_riccati) {
      EXPECT_EQ(ric.info().riccati_decline, RiccatiDecline::None);
    }
    if (i > 0 && last_ws_small > kSmall) {
      EXPECT_FALSE(small.info().prepare_riccati) << i << ": a working set over the cap condenses";
      EXPECT_EQ(small.info().riccati_decline,
                last_small_candidate ? RiccatiDecline::MaxRows : RiccatiDecline::LastStep)
          << i;
      ++declined;
    }
    if (ric.info().prepare_riccati) {
      EXPECT_EQ(ric.info().riccati_rows, last_ws) << i;
    }
    if (last_unsettled) {
      EXPECT_FALSE(ric.info().prepare_riccati) << i << ": after a QP with many changes, condense";
      EXPECT_EQ(ric.info().riccati_decline, RiccatiDecline::LastStep) << i;
      ++unsettled;
    }
    const std::vector<State> xs = ric.states();
    const std::vector<Input> us = ric.inputs();
    Input u_ric, u_cond, u_small;
    ASSERT_EQ(ric.feedback(x, u_ric), Status::Solved) << i;
    ASSERT_EQ(cond.feedback(x, u_cond), Status::Solved) << i;
    ASSERT_EQ(small.feedback(x, u_small), Status::Solved) << i;
    worst_u = std::max(worst_u, (u_small - u_cond).lpNorm<Eigen::Infinity>());
    last_ws_small = static_cast<int>((small.core().qp().workingSet().array() != 0).count());
    last_small_candidate =
        small.info().riccati_step || small.info().qp_iterations <= s_small.riccati_max_changes;
    if (small.info().riccati_step) {
      EXPECT_LE(last_ws_small, kSmall) << i << ": a Riccati step holds at most riccati_max_rows";
    }
    const RtiInfo& info = ric.info();
    EXPECT_EQ(info.riccati_step || info.riccati_fallback, info.prepare_riccati);
    const int ws = static_cast<int>((ric.core().qp().workingSet().array() != 0).count());
    riccati += info.riccati_step;
    const bool with_ws = info.riccati_step && (info.riccati_rows > 0 || info.riccati_changes > 0);
    held += with_ws;
    changed += info.riccati_step && info.riccati_changes > 0;
    fallback += info.riccati_fallback;
    ++kinds[static_cast<int>(stepKind(info))];
    if (info.riccati_fallback) {
      EXPECT_EQ(info.dropped_rows, 2);  // node 0's rows, by the fallback's condensing
    }
    active += ws > 0;
    worst_u = std::max(worst_u, (u_ric - u_cond).lpNorm<Eigen::Infinity>());
    if (info.riccati_step) {
      EXPECT_EQ(info.qp_iterations, 0);
      EXPECT_LE(info.riccati_changes, s_ric.riccati_max_changes);
      EXPECT_LE(ws, s_ric.riccati_max_rows);
      largest = std::max(largest, ws);
      int& checked = with_ws ? checked_held : checked_free;
      if (checked < 10) {
        const SparseKktResult r = compareWithSparseKkt(prob, xs, us, param, x, ric);
        EXPECT_EQ(r.active_rows + r.active_bounds, ws) << i;
        EXPECT_EQ(r.wrong_signs, 0) << i;
        worst_kkt = std::max({worst_kkt, r.du_error, r.dx_error});
        worst_y = std::max(worst_y, r.y_error);
        gap = std::max(gap, r.max_gap);
        ++checked;
      }
    }
    last_ws = ws;
    last_unsettled = !info.riccati_step && info.qp_iterations > s_ric.riccati_max_changes;
    State xn;
    plant.integrate(x, u_cond, xn);  // both follow the same plant state
    x = xn;
  }
  EXPECT_GT(riccati, 20);
  // stepKind() names the same classes.
  EXPECT_EQ(kinds[static_cast<int>(StepKind::Riccati)], riccati - held);
  EXPECT_EQ(kinds[static_cast<int>(StepKind::Held)], held);
  EXPECT_EQ(kinds[static_cast<int>(StepKind::Fallback)], fallback);
  EXPECT_EQ(kinds[static_cast<int>(StepKind::Qp)], 120 - riccati - fallback);
  EXPECT_GT(held, 3) << "Riccati steps should hold working sets on the detour";
  EXPECT_GT(changed, 2) << "and change them";
  EXPECT_GT(fallback, 0) << "the loop should fail the check at least once";
  EXPECT_GT(declined, 0) << "and grow a working set over the small cap";
  EXPECT_GT(unsettled, 0) << "and have QP steps with more changes than a Riccati step may make";
  EXPECT_GT(largest, kSmall) << "which the default cap holds";
  EXPECT_GT(active, 5) << "and have steps with rows or bounds active";
  EXPECT_EQ(checked_free, 10);
  EXPECT_GE(checked_held, 4);
  EXPECT_GT(gap, 1e-6) << "the certificate should include shooting gaps";
  EXPECT_LT(worst_kkt, 1e-9);
  EXPECT_LT(worst_y, 1e-7);
  EXPECT_LT(worst_u, 1e-9);
  std::printf(
      "Riccati shortcut over 120 steps: %d Riccati steps (%d holding a working set of up to %d "
      "entries, %d changing it), %d fallbacks, %d steps with constraints active, %d condensed "
      "with at most %d held; commands within %.1e of condensing every step; sparse KKT within "
      "%.1e, multipliers %.1e relative (%d + %d steps checked, gaps up to %.1e)\n",
      riccati, held, largest, changed, fallback, active, declined, kSmall, worst_u, worst_kkt,
      worst_y, checked_free, checked_held, gap);
}

// setRiccatiShortcut() switches the Riccati step off and on between steps: off, every step
// condenses and gives the commands of a solver built without it; on again, the Riccati steps
// resume.
TEST(CoreRiccati, TheShortcutSwitchesOffAndOnBetweenSteps) {
  const Problem prob;
  RtiSettings s_ric, s_cond;
  s_ric.shift = s_cond.shift = ShiftStrategy::DuplicateLast;
  s_cond.riccati_shortcut = false;
  RtiSolver<Problem> ric(prob, s_ric), cond(prob, s_cond);
  setAllParams(ric, nearParam());
  setAllParams(cond, nearParam());
  State x = test::Unicycle::makeState(0, 0, 0, 0);
  ric.initialize(x, Input::Zero());
  cond.initialize(x, Input::Zero());
  const Rk4<test::Unicycle> plant(prob.model(), prob.dt(), prob.substeps());
  int kinds[3][kNumStepKinds] = {};  // phase (on, off, on again) by StepKind
  double worst_u = 0.0;
  for (int i = 0; i < 90; ++i) {
    const int phase = i / 30;
    if (i == 30) ric.setRiccatiShortcut(false);
    if (i == 60) ric.setRiccatiShortcut(true);
    ASSERT_EQ(ric.prepare(), Status::Solved) << i;
    ASSERT_EQ(cond.prepare(), Status::Solved) << i;
    Input u_ric, u_cond;
    ASSERT_EQ(ric.feedback(x, u_ric), Status::Solved) << i;
    ASSERT_EQ(cond.feedback(x, u_cond), Status::Solved) << i;
    const StepKind k = stepKind(ric.info());
    ++kinds[phase][static_cast<int>(k)];
    if (phase == 1) {
      EXPECT_FALSE(ric.info().prepare_riccati) << i;
      EXPECT_EQ(ric.info().riccati_decline, RiccatiDecline::Off) << i;
      worst_u = std::max(worst_u, (u_ric - u_cond).lpNorm<Eigen::Infinity>());
    }
    State xn;
    plant.integrate(x, u_cond, xn);
    x = xn;
  }
  const auto riccatiSteps = [&](int phase) {
    return kinds[phase][static_cast<int>(StepKind::Riccati)] +
           kinds[phase][static_cast<int>(StepKind::Held)];
  };
  EXPECT_GT(riccatiSteps(0), 20);
  EXPECT_EQ(kinds[1][static_cast<int>(StepKind::Qp)], 30) << "off: every step condenses";
  EXPECT_GT(riccatiSteps(2), 20);
  EXPECT_LT(worst_u, 1e-9);
}

// The Riccati step's settings are checked at construction, by name.
TEST(CoreRiccati, SettingsOutOfRangeAreRejectedByName) {
  const Problem prob;
  for (const auto& [field, bad] : std::vector<std::pair<std::string, RtiSettings>>{
           {"riccati_max_rows",
            [] {
              RtiSettings b;
              b.riccati_max_rows = -1;
              return b;
            }()},
           {"riccati_max_rows",
            [] {
              RtiSettings b;
              b.riccati_max_rows = Condensing<Problem>::kRiccatiRows + 1;
              return b;
            }()},
           {"riccati_max_changes", [] {
              RtiSettings b;
              b.riccati_max_changes = -1;
              return b;
            }()}}) {
    try {
      RtiSolver<Problem> bad_solver(prob, bad);
      ADD_FAILURE() << "expected a throw for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
  RtiSettings edge;
  edge.riccati_max_rows = Condensing<Problem>::kRiccatiRows;
  edge.riccati_max_changes = 0;
  EXPECT_NO_THROW(RtiSolver<Problem>(prob, edge));
}

// A Hessian that is not positive definite (no cost at all: H = 0) is the QP's to regularise: the
// recursion declines and prepare() condenses, though the last step had nothing active.
TEST(CoreRiccati, ASemidefiniteHessianGoesToTheQp) {
  Problem prob;
  prob.w_pos = prob.w_other = prob.w_input = 0.0;
  RtiSolver<Problem> rti(prob);
  setAllParams(rti, detourParam());
  State x = test::Unicycle::makeState(0, 0, 0, 0.5);
  rti.initialize(x, Input::Zero());
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(rti.prepare(), Status::Solved) << i;
    EXPECT_FALSE(rti.info().prepare_riccati) << i;
    // The first preparation has no last step to follow; the others fail at the pivots.
    EXPECT_EQ(rti.info().riccati_decline, i == 0 ? RiccatiDecline::LastStep : RiccatiDecline::Pivot)
        << i;
    Input u;
    ASSERT_EQ(rti.feedback(x, u), Status::Solved) << i;
    EXPECT_TRUE(rti.core().hardWorkingSetEmpty()) << i;
    EXPECT_GT(rti.core().qp().info().regularisation, 0.0) << i;
    EXPECT_TRUE(u.allFinite());
  }
}

// Moving at 1 m/s, 5 cm from an obstacle: no admissible deceleration or turn avoids it.
State collisionCourse() { return test::Unicycle::makeState(1.2, 0, 0, 1.0); }
Param smallObstacle() { return Problem::param(3.0, 0.0, 0.0, 0.0, 1.5, 0.0, 0.25); }

// The hard QP reads the condensing's rows in place (QpSettings::reference_unit_rows). A copy of
// the solver taken after prepare() gives the original's feedback even after the original has
// moved on and re-condensed (its hot start rebinds the QP to the copy's own condensed rows).
TEST(CoreRti, TheHardQpReadsTheCondensedRowsInPlaceAndACopyReadsItsOwn) {
  const Problem prob;
  RtiSolver<Problem> rti(prob, RtiSettings{});
  setAllParams(rti, detourParam());
  State x = test::Unicycle::makeState(0, 0, 0, 0);
  rti.initialize(x, Input::Zero());
  x = closedLoop(rti, prob, x, 20);
  ASSERT_EQ(rti.prepare(), Status::Solved);
  EXPECT_TRUE(rti.core().qp().info().rows_referenced);
  RtiSolver<Problem> copy = rti, reference = rti;
  Input u_ref, u_copy, u_other;
  const Status st_ref = reference.feedback(x, u_ref);
  ASSERT_TRUE(planUpdated(st_ref));
  // The original takes a step from another state and prepares again: its condensed rows change.
  State other = x;
  other(0) += 0.1;
  other(1) += 0.1;
  const Status st_other = rti.feedback(other, u_other);
  ASSERT_TRUE(planUpdated(st_other))
      << toString(st_other) << " qp " << qp::toString(rti.info().qp_status);
  ASSERT_EQ(rti.prepare(), Status::Solved);
  ASSERT_GT((rti.core().condensing().A - copy.core().condensing().A).cwiseAbs().maxCoeff(), 1e-6);
  const Status st_copy = copy.feedback(x, u_copy);
  EXPECT_EQ(st_copy, st_ref);
  EXPECT_TRUE(copy.core().qp().info().rows_referenced);
  EXPECT_LT((u_copy - u_ref).lpNorm<Eigen::Infinity>(), 1e-12);
}

TEST(CoreSoftening, InfeasibleProblemIsSolvedWithSlacksAndSaysSo) {
  const Problem prob;
  RtiSolver<Problem> rti(prob);
  setAllParams(rti, smallObstacle());
  const State x0 = collisionCourse();
  rti.initialize(x0, Input::Zero());
  ASSERT_EQ(rti.prepare(), Status::Solved);
  Input u;
  EXPECT_EQ(rti.feedback(x0, u), Status::SolvedSoftened);
  EXPECT_TRUE(rti.info().softened);
  EXPECT_GT(rti.info().slack_total, 1e-3);
  EXPECT_EQ(rti.info().qp_status, qp::QpStatus::Optimal);
  // The step satisfies every linearised row up to the slack of its row type, and the hard
  // rows (speed limit) exactly.
  const auto& core = rti.core();
  const auto& cond = core.condensing();
  double worst_soft = 0.0, worst_hard = 0.0;
  for (int g = 0; g < 2 * kN + 1; ++g) {
    if (cond.row_dropped(g)) continue;
    const double v = detail::Shooting<Problem>::violation(cond.A.row(g).dot(core.du()),
                                                          core.lbA()(g), core.ubA()(g)) /
                     cond.row_scale(g);
    const bool soft = g % 2 == 0;  // obstacle rows (stage row 0, terminal row)
    (soft ? worst_soft : worst_hard) = std::max(soft ? worst_soft : worst_hard, v);
  }
  EXPECT_GT(worst_soft, 1e-3);
  EXPECT_LE(worst_soft, rti.info().slack_max + 1e-9);
  EXPECT_LT(worst_hard, 1e-9);
  EXPECT_LE(u.cwiseAbs().maxCoeff(), 1.0 + 1e-12);
  std::printf("softened: slack total %.4f max %.4f\n", rti.info().slack_total,
              rti.info().slack_max);
}

TEST(CoreSoftening, InfeasibleWithoutSoftenableRowsKeepsThePlan) {
  Problem prob;
  prob.soft_obstacle = false;
  RtiSolver<Problem> rti(prob);
  setAllParams(rti, smallObstacle());
  const State x0 = collisionCourse();
  rti.initialize(x0, Input(-0.3, 0.2));
  ASSERT_EQ(rti.prepare(), Status::Solved);
  const std::vector<State> xs = rti.states();
  Input u;
  EXPECT_EQ(rti.feedback(x0, u), Status::QpInfeasible);
  EXPECT_FALSE(rti.info().softened);
  EXPECT_EQ(rti.states(), xs);
  EXPECT_EQ(u, Input(-0.3, 0.2)) << "safe input: the plan's input for this sample";
}

TEST(CoreSoftening, FeasibleProblemHasZeroSlacksAndTheHardSolution) {
  const Problem prob;
  RtiSettings hard_s, soft_s;
  soft_s.always_soften = true;
  RtiSolver<Problem> hard(prob, hard_s), soft(prob, soft_s);
  setAllParams(hard, detourParam());
  setAllParams(soft, detourParam());
  State x = test::Unicycle::makeState(0, 0, 0, 0);
  hard.initialize(x, Input::Zero());
  soft.initialize(x, Input::Zero());
  const Rk4<test::Unicycle> plant(prob.model(), prob.dt(), prob.substeps());
  double max_diff = 0.0, max_slack = 0.0;
  int active_steps = 0;
  for (int i = 0; i < 40; ++i) {
    hard.prepare();
    soft.prepare();
    Input uh, us;
    ASSERT_EQ(hard.feedback(x, uh), Status::Solved);
    ASSERT_EQ(soft.feedback(x, us), Status::SolvedSoftened);  // softened QP solved directly
    max_slack = std::max(max_slack, soft.info().slack_total);
    for (int k = 0; k < kN; ++k)
      max_diff =
          std::max(max_diff, (hard.inputs()[k] - soft.inputs()[k]).lpNorm<Eigen::Infinity>());
    if (maxAbs(hard.core().rowDuals()) > 1e-6) ++active_steps;
    State xn;
    plant.integrate(x, uh, xn);
    x = xn;
  }
  EXPECT_GT(active_steps, 5) << "rows must be active for the comparison to mean something";
  EXPECT_LT(max_slack, 1e-9);
  EXPECT_LT(max_diff, 1e-7);
  std::printf("feasible softening: max slack %.2e, max input difference %.2e\n", max_slack,
              max_diff);
}

TEST(CoreLoop, PrepareFeedbackAndSqpAllocateNothing) {
  static_assert(noexcept(std::declval<RtiSolver<Problem>&>().prepare()));
  static_assert(noexcept(
      std::declval<RtiSolver<Problem>&>().feedback(std::declval<State>(), std::declval<Input&>())));
  static_assert(noexcept(std::declval<SqpSolver<Problem>&>().solve(std::declval<State>())));
  if (!test::allocationCountingAvailable()) GTEST_SKIP() << "allocation counting unavailable";
  const Problem prob;
  Problem hard_prob;
  hard_prob.soft_obstacle = false;
  RtiSolver<Problem> rti(prob), rti_hard(hard_prob), rti_near(prob);
  SqpSolver<Problem> sqp(prob);
  setAllParams(rti, detourParam());
  setAllParams(sqp, detourParam());
  setAllParams(rti_hard, smallObstacle());
  State x = test::Unicycle::makeState(0, 0, 0, 0);
  rti.initialize(x, Input::Zero());
  sqp.initialize(x, Input::Zero());
  rti_hard.initialize(collisionCourse(), Input::Zero());
  setAllParams(rti_near, nearParam());
  rti_near.initialize(x, Input::Zero());
  const Rk4<test::Unicycle> plant(prob.model(), prob.dt(), prob.substeps());
  State bad = x, x_near = x;
  bad(2) = std::numeric_limits<double>::quiet_NaN();
  const int asserts_before = test::eigenAssertFailures().load();
  test::AllocationCounter counter;
  Eigen::internal::set_is_malloc_allowed(false);
  int solved = 0, riccati = 0, fallback = 0;
  const QpStart modes[4] = {QpStart::Hot, QpStart::Factored, QpStart::Warm, QpStart::Cold};
  for (int i = 0; i < 40; ++i) {
    rti.setQpStart(modes[i / 10]);
    rti.prepare();
    Input u;
    solved += rti.feedback(x, u) == Status::Solved;
    State xn;
    plant.integrate(x, u, xn);
    x = xn;
  }
  // The Riccati shortcut: to a near reference (Riccati steps), then a far one (a fallback, then
  // Riccati steps that hold and change working sets).
  int held = 0;
  for (int i = 0; i < 40; ++i) {
    if (i == 30) setAllParams(rti_near, detourParam());
    rti_near.prepare();
    Input u;
    solved += rti_near.feedback(x_near, u) == Status::Solved;
    const RtiInfo& info = rti_near.info();
    riccati += info.riccati_step;
    held += info.riccati_step && info.riccati_changes > 0;
    fallback += info.riccati_fallback;
    State xn;
    plant.integrate(x_near, u, xn);
    x_near = xn;
  }
  rti.prepare();
  Input u;
  const Status bad_status = rti.feedback(bad, u);
  // Softened and infeasible paths.
  rti.setParameter(0, smallObstacle());
  rti_hard.prepare();
  const Status infeasible = rti_hard.feedback(collisionCourse(), u);
  const SqpStatus sqp_status = sqp.solve(test::Unicycle::makeState(0, 0, 0, 0));
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(counter.count(), 0);
  EXPECT_EQ(test::eigenAssertFailures().load(), asserts_before);
  EXPECT_EQ(solved, 80);
  EXPECT_GT(riccati, 0) << "the counted loop should include Riccati steps";
  EXPECT_GT(fallback, 0) << "and a fallback from one";
  EXPECT_GT(held, 0) << "and Riccati steps that change their working set";
  EXPECT_EQ(bad_status, Status::InvalidMeasurement);
  EXPECT_EQ(infeasible, Status::QpInfeasible);
  EXPECT_EQ(sqp_status, SqpStatus::Converged);
}

TEST(CoreLoop, SoftenedPathAllocatesNothing) {
  if (!test::allocationCountingAvailable()) GTEST_SKIP() << "allocation counting unavailable";
  const Problem prob;
  RtiSolver<Problem> rti(prob);
  setAllParams(rti, smallObstacle());
  rti.initialize(collisionCourse(), Input::Zero());
  test::AllocationCounter counter;
  Eigen::internal::set_is_malloc_allowed(false);
  rti.prepare();
  Input u;
  const Status st = rti.feedback(collisionCourse(), u);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(counter.count(), 0);
  EXPECT_EQ(st, Status::SolvedSoftened);
}

class CoreBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    setAllParams(rti, detourParam());
    x = test::Unicycle::makeState(0, 0, 0, 0);
    rti.initialize(x, Input(0.4, 0.1));
    // One good step so that a plan exists and time has advanced.
    ASSERT_EQ(rti.prepare(), Status::Solved);
    Input u;
    ASSERT_EQ(rti.feedback(x, u), Status::Solved);
    ASSERT_EQ(rti.prepare(), Status::Solved);
    xs = rti.states();
    us = rti.inputs();
    expected_safe = us[0];
  }
  Problem prob;
  RtiSolver<Problem> rti{prob};
  State x;
  std::vector<State> xs;
  std::vector<Input> us;
  Input expected_safe;
};

TEST_F(CoreBadInput, NanOrInfMeasurementIsRejectedAndThePlanKept) {
  for (double bad :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    State x0 = x;
    x0(1) = bad;
    Input u = Input::Constant(123.0);
    EXPECT_EQ(rti.feedback(x0, u), Status::InvalidMeasurement);
    EXPECT_EQ(rti.states(), xs);
    EXPECT_EQ(rti.inputs(), us);
    EXPECT_EQ(u, expected_safe);
    EXPECT_EQ(rti.feedback(x, u), Status::NotPrepared) << "a new prepare() is needed";
    EXPECT_EQ(u, us[1]) << "the plan's next input";
    ASSERT_EQ(rti.prepare(), Status::Solved);
    xs = rti.states();
    us = rti.inputs();
    expected_safe = us[0];
  }
}

TEST_F(CoreBadInput, OffManifoldMeasurementIsRejected) {
  State x0 = x;
  x0.segment<2>(2) *= 1.5;  // |(c, s)| = 1.5: not a heading
  Input u;
  EXPECT_EQ(rti.feedback(x0, u), Status::InvalidMeasurement);
  EXPECT_EQ(rti.states(), xs);
  EXPECT_EQ(u, expected_safe);
}

TEST_F(CoreBadInput, SlightlyOffManifoldMeasurementIsRenormalisedAndReported) {
  State x0 = x;
  x0.segment<2>(2) *= 1.0 + 1e-5;
  Input u;
  EXPECT_EQ(rti.feedback(x0, u), Status::Solved);
  EXPECT_TRUE(rti.info().measurement_renormalized);
  EXPECT_NEAR(rti.info().measurement_deviation, 1e-5, 1e-7);
  EXPECT_NEAR(rti.states()[0].segment<2>(2).norm(), 1.0, 1e-15);
}

TEST_F(CoreBadInput, NonFiniteParameterRefusesPrepare) {
  // Recreate the state before prepare(): feed back, then break a parameter.
  Input u;
  ASSERT_EQ(rti.feedback(x, u), Status::Solved);
  xs = rti.states();
  us = rti.inputs();
  Param p = detourParam();
  p(6) = std::numeric_limits<double>::infinity();
  rti.setParameter(7, p);
  EXPECT_EQ(rti.prepare(), Status::InvalidParameters);
  EXPECT_EQ(rti.states(), xs) << "no shift on refusal";
  Input u2;
  EXPECT_EQ(rti.feedback(x, u2), Status::InvalidParameters);
  EXPECT_EQ(u2, us[1]) << "the plan's input for this sample";
  SqpSolver<Problem> sqp(prob);
  setAllParams(sqp, p);
  sqp.initialize(x, Input::Zero());
  EXPECT_EQ(sqp.solve(x), SqpStatus::InvalidParameters);
  rti.setParameter(7, detourParam());
  EXPECT_EQ(rti.prepare(), Status::Solved);
}

TEST(CoreBadSettings, InvalidSettingsThrowNamingTheField) {
  const Problem prob;
  RtiSettings s;
  s.slack_penalty = -1.0;
  try {
    RtiSolver<Problem> rti(prob, s);
    FAIL() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("slack_penalty"), std::string::npos);
  }
}

}  // namespace
}  // namespace pnmpc
