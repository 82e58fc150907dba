// The SQP driver against Ipopt on the very same discretised NLP: the unicycle OCP of
// tests/core/unicycle.hpp in single-shooting form (states eliminated by the same RK4, so the
// problem is identical to the multiple-shooting one once the gaps close), with the same cost,
// rows and input bounds. Ipopt gets exact first derivatives from forward sensitivities computed
// here, independently of the core's condensing, and a limited-memory Hessian.
#include <gtest/gtest.h>
#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <vector>

#include "core/unicycle.hpp"
#include "pnmpc/core/integrator.hpp"
#include "pnmpc/core/sqp.hpp"

namespace pnmpc {
namespace {

constexpr int kN = 20;
using Problem = test::UnicycleProblem<kN>;
using State = test::Unicycle::State;
using Input = test::Unicycle::Input;
using Tangent = test::Unicycle::Tangent;
using Param = Problem::Param;
constexpr int kNu = 2, kNdx = 4, kNv = kN * kNu;
constexpr int kRows = (kN - 1) * Problem::kNc + Problem::kNcN;  // rows of c_0 are fixed by x0

class UnicycleNlp : public Ipopt::TNLP {
 public:
  UnicycleNlp(const Problem& prob, const Param& p, const State& x0, const Eigen::VectorXd& u0)
      : prob_(prob), p_(p), x0_(x0), u_start_(u0), rk4_(prob.model(), prob.dt(), prob.substeps()) {}

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = kNv;
    m = kRows;
    nnz_jac = kNv * kRows;
    nnz_h = 0;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index,
                       Ipopt::Number* gl, Ipopt::Number* gu) override {
    for (int k = 0; k < kN; ++k) {
      Input lo, hi;
      prob_.inputBounds(k, lo, hi);
      for (int i = 0; i < kNu; ++i) {
        xl[k * kNu + i] = lo(i);
        xu[k * kNu + i] = hi(i);
      }
    }
    evaluate(u_start_.data());
    for (int i = 0; i < kRows; ++i) {
      gl[i] = std::isfinite(lo_(i)) ? lo_(i) : -2e19;
      gu[i] = std::isfinite(hi_(i)) ? hi_(i) : 2e19;
    }
    return true;
  }
  bool get_starting_point(Ipopt::Index, bool, Ipopt::Number* x, bool, Ipopt::Number*,
                          Ipopt::Number*, Ipopt::Index, bool, Ipopt::Number*) override {
    for (int j = 0; j < kNv; ++j) x[j] = u_start_(j);
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    evaluate(x);
    f = f_;
    return true;
  }
  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    evaluate(x);
    for (int j = 0; j < kNv; ++j) g[j] = grad_(j);
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Number* g) override {
    evaluate(x);
    for (int i = 0; i < kRows; ++i) g[i] = c_(i);
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index,
                  Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override {
    if (values == nullptr) {
      for (int i = 0; i < kRows; ++i)
        for (int j = 0; j < kNv; ++j) {
          iRow[i * kNv + j] = i;
          jCol[i * kNv + j] = j;
        }
      return true;
    }
    evaluate(x);
    for (int i = 0; i < kRows; ++i)
      for (int j = 0; j < kNv; ++j) values[i * kNv + j] = jac_(i, j);
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index, const Ipopt::Number* x,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Index,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number obj,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    status_ = status;
    u_opt_ = Eigen::Map<const Eigen::VectorXd>(x, kNv);
    f_opt_ = obj;
  }

  Ipopt::SolverReturn status_ = Ipopt::INTERNAL_ERROR;
  Eigen::VectorXd u_opt_;
  double f_opt_ = 0.0;

 private:
  // Forward simulation with tangent sensitivities S_k = d x_k / d u (kNdx x kNv).
  void evaluate(const double* u) {
    std::vector<State> xs(kN + 1);
    xs[0] = x0_;
    Eigen::Matrix<double, kNdx, kNv> S = Eigen::Matrix<double, kNdx, kNv>::Zero();
    f_ = 0.0;
    grad_.setZero(kNv);
    c_.setZero(kRows);
    lo_.setZero(kRows);
    hi_.setZero(kRows);
    jac_.setZero(kRows, kNv);
    int row = 0;
    for (int k = 0; k <= kN; ++k) {
      if (k < kN) {
        const Input uk(u[k * kNu], u[k * kNu + 1]);
        Problem::Vec<7> r, w;
        Problem::Mat<7, 4> Jx;
        Problem::Mat<7, 2> Ju;
        prob_.stageResidual(k, xs[k], uk, p_, r, Jx, Ju);
        prob_.stageWeights(k, w);
        f_ += 0.5 * r.dot(w.asDiagonal() * r);
        Eigen::Matrix<double, 7, kNv> J = Jx * S;
        J.middleCols<kNu>(k * kNu) += Ju;
        grad_ += J.transpose() * (w.asDiagonal() * r);
        if (k > 0) {
          Problem::Vec<2> c, lo, hi;
          Problem::Mat<2, 4> Cx;
          Problem::Mat<2, 2> Cu;
          prob_.stageConstraints(k, xs[k], uk, p_, c, lo, hi, Cx, Cu);
          c_.segment<2>(row) = c;
          lo_.segment<2>(row) = lo;
          hi_.segment<2>(row) = hi;
          jac_.middleRows<2>(row) = Cx * S;
          jac_.block<2, kNu>(row, k * kNu) += Cu;
          row += 2;
        }
        Rk4<test::Unicycle>::MatrixA A;
        Rk4<test::Unicycle>::MatrixB B;
        rk4_.integrate(xs[k], uk, xs[k + 1], A, B);
        const Eigen::Matrix<double, kNdx, kNv> Sn = A * S;
        S = Sn;
        S.middleCols<kNu>(k * kNu) += B;
      } else {
        Problem::Vec<5> r, w;
        Problem::Mat<5, 4> Jx;
        prob_.terminalResidual(xs[kN], p_, r, Jx);
        prob_.terminalWeights(w);
        f_ += 0.5 * r.dot(w.asDiagonal() * r);
        grad_ += (Jx * S).transpose() * (w.asDiagonal() * r);
        Problem::Vec<1> c, lo, hi;
        Problem::Mat<1, 4> Cx;
        prob_.terminalConstraints(xs[kN], p_, c, lo, hi, Cx);
        c_(row) = c(0);
        lo_(row) = lo(0);
        hi_(row) = hi(0);
        jac_.row(row) = Cx * S;
      }
    }
  }

  const Problem& prob_;
  Param p_;
  State x0_;
  Eigen::VectorXd u_start_;
  Rk4<test::Unicycle> rk4_;
  double f_ = 0.0;
  Eigen::VectorXd grad_, c_, lo_, hi_;
  Eigen::MatrixXd jac_;
};

std::vector<State> rollout(const Problem& prob, const State& x0, const Eigen::VectorXd& u) {
  const Rk4<test::Unicycle> rk4(prob.model(), prob.dt(), prob.substeps());
  std::vector<State> xs(kN + 1);
  xs[0] = x0;
  for (int k = 0; k < kN; ++k) rk4.integrate(xs[k], u.segment<kNu>(k * kNu), xs[k + 1]);
  return xs;
}

struct Scenario {
  const char* name;
  Param p;
  State x0;
};

TEST(CoreSqpVsIpopt, SameSolutionFromSeveralStartingPoints) {
  const Problem prob;
  const Scenario scenarios[] = {
      {"detour", Problem::param(3.0, 0.0, 0.0, 0.0, 1.5, 0.05, 0.5),
       test::Unicycle::makeState(0, 0, 0, 0)},
      {"blocked", Problem::param(1.8, 0.0, 0.0, 0.0, 2.0, 0.0, 0.5),
       test::Unicycle::makeState(0.5, -0.2, 0.3, 0.4)},
  };
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> U(-0.5, 0.5);
  for (const Scenario& sc : scenarios) {
    std::vector<Eigen::VectorXd> starts(3, Eigen::VectorXd::Zero(kNv));
    for (int k = 0; k < kN; ++k) starts[1].segment<kNu>(k * kNu) = Input(0.5, 0.2);
    for (int j = 0; j < kNv; ++j) starts[2](j) = U(rng);
    for (std::size_t s = 0; s < starts.size(); ++s) {
      SCOPED_TRACE(std::string(sc.name) + " start " + std::to_string(s));
      // SQP from the rollout of the starting inputs.
      SqpSolver<Problem> sqp(prob);
      for (int k = 0; k <= kN; ++k) sqp.setParameter(k, sc.p);
      std::vector<Input> us(kN);
      for (int k = 0; k < kN; ++k) us[k] = starts[s].segment<kNu>(k * kNu);
      sqp.setTrajectory(rollout(prob, sc.x0, starts[s]), us);
      ASSERT_EQ(sqp.solve(sc.x0), SqpStatus::Converged)
          << sqp.info().iterations << " stat " << sqp.info().stationarity;
      // Ipopt on the same NLP.
      Ipopt::SmartPtr<UnicycleNlp> nlp = new UnicycleNlp(prob, sc.p, sc.x0, starts[s]);
      Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
      app->Options()->SetNumericValue("tol", 1e-11);
      app->Options()->SetNumericValue("constr_viol_tol", 1e-12);
      app->Options()->SetIntegerValue("max_iter", 3000);
      app->Options()->SetIntegerValue("print_level", 0);
      app->Options()->SetStringValue("sb", "yes");
      app->Options()->SetStringValue("hessian_approximation", "limited-memory");
      app->Options()->SetStringValue("nlp_scaling_method", "none");
      ASSERT_EQ(app->Initialize(), Ipopt::Solve_Succeeded);
      const Ipopt::ApplicationReturnStatus ist = app->OptimizeTNLP(nlp);
      ASSERT_TRUE(ist == Ipopt::Solve_Succeeded || ist == Ipopt::Solved_To_Acceptable_Level)
          << "Ipopt status " << ist;
      Eigen::VectorXd u_sqp(kNv);
      for (int k = 0; k < kN; ++k) u_sqp.segment<kNu>(k * kNu) = sqp.inputs()[k];
      const double du = (u_sqp - nlp->u_opt_).lpNorm<Eigen::Infinity>();
      const std::vector<State> xi = rollout(prob, sc.x0, nlp->u_opt_);
      double dx = 0.0;
      for (int k = 0; k <= kN; ++k)
        dx = std::max(dx, (xi[k] - sqp.states()[k]).lpNorm<Eigen::Infinity>());
      const double df = std::abs(sqp.info().objective - nlp->f_opt_) / std::abs(nlp->f_opt_);
      EXPECT_LT(df, 1e-6);
      EXPECT_LT(du, 1e-5);
      EXPECT_LT(dx, 1e-5);
      std::printf(
          "%s start %zu: SQP %d its, f %.10f; Ipopt f %.10f; rel df %.1e, du %.1e, dx %.1e\n",
          sc.name, s, sqp.info().iterations, sqp.info().objective, nlp->f_opt_, df, du, dx);
    }
  }
}

}  // namespace
}  // namespace pnmpc
