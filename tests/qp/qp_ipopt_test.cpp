// Against Ipopt (interior point, tolerance 1e-12) on 200 random QPs: the same optimal objective
// within 1e-7 relative.
#include <IpStdCInterface.h>
#include <gtest/gtest.h>

#include <random>

#include "pnmpc/core/qp/active_set.hpp"
#include "qp/qp_test_util.hpp"

namespace pnmpc::qp {
namespace {

struct IpoptData {
  const test::RandomQp* q;
};

Bool evalF(Index n, Number* x, Bool, Number* f, UserDataPtr p) {
  const auto& q = *static_cast<IpoptData*>(p)->q;
  Eigen::Map<const Eigen::VectorXd> z(x, n);
  *f = 0.5 * z.dot(q.H * z) + q.h.dot(z);
  return 1;
}
Bool evalGradF(Index n, Number* x, Bool, Number* g, UserDataPtr p) {
  const auto& q = *static_cast<IpoptData*>(p)->q;
  Eigen::Map<const Eigen::VectorXd> z(x, n);
  Eigen::Map<Eigen::VectorXd>(g, n) = q.H * z + q.h;
  return 1;
}
Bool evalG(Index n, Number* x, Bool, Index m, Number* g, UserDataPtr p) {
  const auto& q = *static_cast<IpoptData*>(p)->q;
  Eigen::Map<const Eigen::VectorXd> z(x, n);
  if (m > 0) Eigen::Map<Eigen::VectorXd>(g, m) = q.A * z;
  return 1;
}
Bool evalJacG(Index n, Number*, Bool, Index m, Index, Index* iRow, Index* jCol, Number* values,
              UserDataPtr p) {
  const auto& q = *static_cast<IpoptData*>(p)->q;
  int k = 0;
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < n; ++j, ++k) {
      if (values) {
        values[k] = q.A(i, j);
      } else {
        iRow[k] = i;
        jCol[k] = j;
      }
    }
  }
  return 1;
}
Bool evalH(Index n, Number*, Bool, Number obj_factor, Index, Number*, Bool, Index, Index* iRow,
           Index* jCol, Number* values, UserDataPtr p) {
  const auto& q = *static_cast<IpoptData*>(p)->q;
  int k = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= i; ++j, ++k) {
      if (values) {
        values[k] = obj_factor * q.H(i, j);
      } else {
        iRow[k] = i;
        jCol[k] = j;
      }
    }
  }
  return 1;
}

bool solveWithIpopt(const test::RandomQp& q, double* objective) {
  const int n = int(q.H.rows()), m = int(q.A.rows());
  auto clip = [](Eigen::VectorXd v) {
    for (int i = 0; i < v.size(); ++i) v(i) = std::max(-1e20, std::min(1e20, v(i)));
    return v;
  };
  Eigen::VectorXd xl = clip(q.lb), xu = clip(q.ub), gl = clip(q.lbA), gu = clip(q.ubA);
  IpoptProblem prob =
      CreateIpoptProblem(n, xl.data(), xu.data(), m, gl.data(), gu.data(), n * m, n * (n + 1) / 2,
                         0, &evalF, &evalG, &evalGradF, &evalJacG, &evalH);
  if (!prob) return false;
  AddIpoptIntOption(prob, const_cast<char*>("print_level"), 0);
  AddIpoptStrOption(prob, const_cast<char*>("sb"), const_cast<char*>("yes"));
  AddIpoptNumOption(prob, const_cast<char*>("tol"), 1e-12);
  AddIpoptNumOption(prob, const_cast<char*>("bound_relax_factor"), 0.0);
  AddIpoptStrOption(prob, const_cast<char*>("hessian_constant"), const_cast<char*>("yes"));
  AddIpoptStrOption(prob, const_cast<char*>("jac_c_constant"), const_cast<char*>("yes"));
  AddIpoptStrOption(prob, const_cast<char*>("jac_d_constant"), const_cast<char*>("yes"));
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  IpoptData data{&q};
  double obj = 0;
  const ApplicationReturnStatus st =
      IpoptSolve(prob, x.data(), nullptr, &obj, nullptr, nullptr, nullptr, &data);
  FreeIpoptProblem(prob);
  *objective = obj;
  return st == Solve_Succeeded || st == Solved_To_Acceptable_Level;
}

TEST(QpIpopt, TwoHundredRandomQpsMatchIpoptObjective) {
  std::mt19937 rng(71);
  int compared = 0;
  double worst = 0;
  for (int t = 0; t < 200; ++t) {
    const int n = 2 + t % 25, m = (t * 7) % 50;
    test::RandomQp q = test::makeRandomQp(rng, n, m, 0.6, t % 3 == 0);
    ActiveSetQp<> s(n, m);
    ASSERT_EQ(s.solve(q.H, q.h, q.A, q.lb, q.ub, q.lbA, q.ubA), QpStatus::Optimal) << t;
    double f_ipopt = 0;
    ASSERT_TRUE(solveWithIpopt(q, &f_ipopt)) << "Ipopt failed on problem " << t;
    const double rel = std::abs(s.info().objective - f_ipopt) / std::max(1.0, std::abs(f_ipopt));
    worst = std::max(worst, rel);
    EXPECT_LT(rel, 1e-7) << "problem " << t << ": ours " << s.info().objective << ", Ipopt "
                         << f_ipopt;
    ++compared;
  }
  std::printf("Ipopt comparison: %d problems, worst relative objective difference %.2e\n", compared,
              worst);
}

}  // namespace
}  // namespace pnmpc::qp
