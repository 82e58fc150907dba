// The SQP solution of the quad two-pair OCP against Ipopt on the very same discretised NLP
// (single shooting with the same RK4, cost and rows), from several initial states, with the
// hard FoV rows active in some of them.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "control/control_fixtures.hpp"
#include "pnmpc/control/gtmr_ocp.hpp"
#include "pnmpc/core/sqp.hpp"
#include "support/single_shooting_nlp.hpp"

namespace pnmpc {
namespace {

constexpr int kN = 10;
using Ocp = GtmrOcp<4, 2, kN>;
using Nlp = test::SingleShootingNlp<Ocp>;

struct Case {
  const char* name;
  Eigen::Vector3d p0, v0, theta0, p_ref;
};

// Ipopt uses the exact Gauss-Newton Hessian of the single-shooting objective and unrelaxed bounds
// (the defaults of SingleShootingNlp) and converges to tol 1e-11 in under 100 iterations; with
// its limited-memory Hessian it hits the 5000-iteration cap on every case (the weights range
// from 30 down to 1e-4).
TEST(GtmrSqpVsIpopt, QuadTwoPairsSameSolution) {
  const Gtmr<4> quad(presets::quadrotorX());
  const Ocp ocp(quad, 0.1, 1, GtmrWeights{}, {test::frontCamera(), test::downCamera()}, {{0}, {1}});
  const Eigen::Vector3d wall(6.0, 0.0, 1.0), ground(0.0, 0.0, 0.0);
  const Case cases[] = {
      {"hover-small-step", {0, 0, 1}, {0, 0, 0}, {0, 0, 0}, {0.3, 0.1, 1.0}},
      // Off the plane y = 0: on it the problem is mirror-symmetric (the X quad, both cameras
      // and both features) and has two mirror-image minimisers of one objective value; a GCC
      // -O2 build's SQP went to the other one than Ipopt (rel df 1.9e-14, du 29).
      {"fov-active-step", {0, 0, 1}, {0, 0, 0}, {0, 0, 0}, {2.0, 0.15, 1.0}},
      {"moving-tilted", {0.2, -0.1, 1.1}, {0.5, 0.2, 0}, {0.05, -0.05, 0.2}, {1.5, 0.3, 1.0}},
  };
  int cases_with_active_fov = 0;
  for (const Case& cs : cases) {
    SCOPED_TRACE(cs.name);
    Gtmr<4>::Thrusts g;
    quad.hoverThrusts(quatIdentity(), g);
    Gtmr<4>::State x0 = Gtmr<4>::makeState(cs.p0, quatExp(cs.theta0), g);
    x0.segment<3>(Gtmr<4>::kV) = cs.v0;
    Ocp::Param p = Ocp::Param::Zero();
    p.segment<3>(Ocp::kPp) = cs.p_ref;
    p.segment<4>(Ocp::kPq) = quatIdentity();
    p.segment<3>(Ocp::kPfeat) = wall;
    p.segment<3>(Ocp::kPfeat + 6) = ground;
    const std::vector<Ocp::Param> params(kN + 1, p);

    SqpSolver<Ocp> sqp(ocp);
    for (int k = 0; k <= kN; ++k) sqp.setParameter(k, p);
    const Eigen::VectorXd u_start = Eigen::VectorXd::Zero(kN * 4);
    Ipopt::SmartPtr<Nlp> nlp = new Nlp(ocp, params, x0, u_start);
    std::vector<Gtmr<4>::Input> us(kN, Gtmr<4>::Input::Zero());
    sqp.setTrajectory(nlp->rollout(u_start), us);
    ASSERT_EQ(sqp.solve(x0), SqpStatus::Converged)
        << sqp.info().iterations << " its, stationarity " << sqp.info().stationarity;
    const auto t0 = std::chrono::steady_clock::now();
    const Ipopt::ApplicationReturnStatus ist = nlp->solve(nlp);
    const double ipopt_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_TRUE(ist == Ipopt::Solve_Succeeded || ist == Ipopt::Solved_To_Acceptable_Level)
        << "Ipopt status " << ist;
    Eigen::VectorXd u_sqp(kN * 4);
    for (int k = 0; k < kN; ++k) u_sqp.segment<4>(4 * k) = sqp.inputs()[k];
    const double df = std::abs(sqp.info().objective - nlp->f_opt_) / std::abs(nlp->f_opt_);
    const double du = (u_sqp - nlp->u_opt_).lpNorm<Eigen::Infinity>();
    EXPECT_LT(df, 1e-6);
    EXPECT_LT(du, 1e-4 * std::max(1.0, nlp->u_opt_.lpNorm<Eigen::Infinity>()));
    // FoV rows at a bound at the optimum (the thrust rows are never active in these cases).
    const int active = nlp->active_rows_;
    if (active > 0) ++cases_with_active_fov;
    std::printf(
        "%s: SQP %d its f %.10g; Ipopt %d its %.2f s f %.10g; rel df %.1e, du %.1e; %d rows "
        "active\n",
        cs.name, sqp.info().iterations, sqp.info().objective, nlp->iterations_, ipopt_s,
        nlp->f_opt_, df, du, active);
  }
  EXPECT_GE(cases_with_active_fov, 1);
}

}  // namespace
}  // namespace pnmpc
