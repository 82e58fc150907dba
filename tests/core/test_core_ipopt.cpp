// The SQP driver against Ipopt on the very same discretised NLP: the unicycle OCP of
// tests/core/unicycle.hpp in single-shooting form (tests/support/single_shooting_nlp.hpp: states
// eliminated by the same RK4, so the problem is identical to the multiple-shooting one once the
// gaps close), with the same cost, rows and input bounds.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <vector>

#include "core/unicycle.hpp"
#include "pnmpc/core/integrator.hpp"
#include "pnmpc/core/sqp.hpp"
#include "support/single_shooting_nlp.hpp"

namespace pnmpc {
namespace {

constexpr int kN = 20;
using Problem = test::UnicycleProblem<kN>;
using State = test::Unicycle::State;
using Input = test::Unicycle::Input;
using Param = Problem::Param;
constexpr int kNu = 2, kNv = kN * kNu;

using Nlp = test::SingleShootingNlp<Problem>;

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
      Ipopt::SmartPtr<Nlp> nlp = new Nlp(prob, std::vector<Param>(kN + 1, sc.p), sc.x0, starts[s]);
      // SQP from the rollout of the starting inputs.
      SqpSolver<Problem> sqp(prob);
      for (int k = 0; k <= kN; ++k) sqp.setParameter(k, sc.p);
      std::vector<Input> us(kN);
      for (int k = 0; k < kN; ++k) us[k] = starts[s].segment<kNu>(k * kNu);
      sqp.setTrajectory(nlp->rollout(starts[s]), us);
      ASSERT_EQ(sqp.solve(sc.x0), SqpStatus::Converged)
          << sqp.info().iterations << " stat " << sqp.info().stationarity;
      // Ipopt on the same NLP.
      const Ipopt::ApplicationReturnStatus ist = nlp->solve(nlp);
      ASSERT_TRUE(ist == Ipopt::Solve_Succeeded || ist == Ipopt::Solved_To_Acceptable_Level)
          << "Ipopt status " << ist;
      Eigen::VectorXd u_sqp(kNv);
      for (int k = 0; k < kN; ++k) u_sqp.segment<kNu>(k * kNu) = sqp.inputs()[k];
      const double du = (u_sqp - nlp->u_opt_).lpNorm<Eigen::Infinity>();
      const std::vector<State> xi = nlp->rollout(nlp->u_opt_);
      double dx = 0.0;
      for (int k = 0; k <= kN; ++k)
        dx = std::max(dx, (xi[k] - sqp.states()[k]).lpNorm<Eigen::Infinity>());
      const double df = std::abs(sqp.info().objective - nlp->f_opt_) / std::abs(nlp->f_opt_);
      EXPECT_LT(df, 1e-6);
      EXPECT_LT(du, 1e-5);
      EXPECT_LT(dx, 1e-5);
      std::printf(
          "%s start %zu: SQP %d its, f %.10f; Ipopt %d its, f %.10f; rel df %.1e, du %.1e, dx "
          "%.1e\n",
          sc.name, s, sqp.info().iterations, sqp.info().objective, nlp->iterations_, nlp->f_opt_,
          df, du, dx);
    }
  }
}

}  // namespace
}  // namespace pnmpc
