// Random QP generators with a known solution, shared by the QP tests.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <limits>
#include <random>

namespace pnmpc::qp::test {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

struct RandomQp {
  Eigen::MatrixXd H, A;
  Eigen::VectorXd h, lb, ub, lbA, ubA, z;  // z: the solution the data were built around
};

// A strictly convex QP whose optimum z* is known and where about half the bounds and rows are
// active (lower, upper or equality), with strictly positive multipliers: h = -H z* + yb + A'yc.
// Some rows are scaled by tiny or large factors to exercise row scaling.
/// prefix_rows: row i is zero beyond column ceil((i + 1) n / m) (plus jitter), and one row in
/// twenty is zero: the block lower triangular rows of condensed MPC, for the solver's
/// row-prefix products.
inline RandomQp makeRandomQp(std::mt19937& rng, int n, int m, double active_fraction = 0.5,
                             bool wild_row_scales = true, bool prefix_rows = false) {
  std::normal_distribution<double> N01(0.0, 1.0);
  std::uniform_real_distribution<double> U01(0.0, 1.0);
  RandomQp q;
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) M(i, j) = N01(rng);
  q.H = M * M.transpose() / n;
  q.H.diagonal().array() += 0.1 + U01(rng);
  q.z.resize(n);
  for (int i = 0; i < n; ++i) q.z(i) = N01(rng);
  q.A.resize(m, n);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < n; ++j) q.A(i, j) = N01(rng);
    if (wild_row_scales && U01(rng) < 0.1) q.A.row(i) *= (U01(rng) < 0.5 ? 7e-5 : 3e2);
    if (prefix_rows) {
      const int jitter = std::uniform_int_distribution<int>(-2, 2)(rng);
      const int len = U01(rng) < 0.05 ? 0 : std::clamp(((i + 1) * n + m - 1) / m + jitter, 1, n);
      q.A.row(i).tail(n - len).setZero();
    }
  }
  Eigen::VectorXd yb = Eigen::VectorXd::Zero(n), yc = Eigen::VectorXd::Zero(m);
  q.lb.resize(n);
  q.ub.resize(n);
  // At most n - 1 active constraints in total, so the active normals stay (generically)
  // independent.
  int budget = n - 1;
  for (int j = 0; j < n; ++j) {
    const double r = U01(rng);
    if (budget > 0 && r < active_fraction * 0.5) {
      q.lb(j) = q.z(j);
      q.ub(j) = U01(rng) < 0.3 ? INFINITY : q.z(j) + 0.5 + U01(rng);
      yb(j) = 0.1 + U01(rng);
      --budget;
    } else if (budget > 0 && r < active_fraction) {
      q.ub(j) = q.z(j);
      q.lb(j) = U01(rng) < 0.3 ? -INFINITY : q.z(j) - 0.5 - U01(rng);
      yb(j) = -(0.1 + U01(rng));
      --budget;
    } else {
      q.lb(j) = U01(rng) < 0.2 ? -INFINITY : q.z(j) - 0.1 - U01(rng);
      q.ub(j) = U01(rng) < 0.2 ? INFINITY : q.z(j) + 0.1 + U01(rng);
    }
  }
  q.lbA.resize(m);
  q.ubA.resize(m);
  const Eigen::VectorXd Az = q.A * q.z;
  for (int i = 0; i < m; ++i) {
    const double r = U01(rng), s = q.A.row(i).norm();
    if (s == 0.0) {  // a zero row (prefix_rows): 0 inside its bounds, never active
      q.lbA(i) = U01(rng) < 0.3 ? -INFINITY : -0.1 - U01(rng);
      q.ubA(i) = U01(rng) < 0.3 ? INFINITY : 0.1 + U01(rng);
    } else if (budget > 0 && r < active_fraction * 0.45) {
      q.lbA(i) = Az(i);
      q.ubA(i) = U01(rng) < 0.5 ? INFINITY : Az(i) + s * (0.5 + U01(rng));
      yc(i) = (0.1 + U01(rng)) / s;
      --budget;
    } else if (budget > 0 && r < active_fraction * 0.9) {
      q.ubA(i) = Az(i);
      q.lbA(i) = U01(rng) < 0.5 ? -INFINITY : Az(i) - s * (0.5 + U01(rng));
      yc(i) = -(0.1 + U01(rng)) / s;
      --budget;
    } else if (budget > 0 && r < active_fraction) {
      q.lbA(i) = q.ubA(i) = Az(i);
      yc(i) = N01(rng) / s;
      --budget;
    } else {
      q.lbA(i) = U01(rng) < 0.3 ? -INFINITY : Az(i) - s * (0.1 + U01(rng));
      q.ubA(i) = U01(rng) < 0.3 ? INFINITY : Az(i) + s * (0.1 + U01(rng));
    }
  }
  q.h = -q.H * q.z + yb + q.A.transpose() * yc;
  return q;
}

// Independent KKT check in the caller's scaling, rows normalised: returns the largest residual.
template <typename Solver>
double independentKkt(const RandomQp& q, const Solver& s) {
  const Eigen::VectorXd z = s.primal();
  const Eigen::VectorXd yb = s.dualBounds();
  const Eigen::VectorXd yc = s.dualRows();
  const int n = int(z.size()), m = int(q.A.rows());
  Eigen::VectorXd stat = q.H * z + q.h - yb - q.A.transpose() * yc;
  double ref = std::max({1.0, (q.H * z).lpNorm<Eigen::Infinity>(), q.h.lpNorm<Eigen::Infinity>()});
  double res = stat.lpNorm<Eigen::Infinity>() / ref;
  const Eigen::VectorXd Az = q.A * z;
  for (int j = 0; j < n; ++j) {
    res = std::max(res, q.lb(j) - z(j));
    res = std::max(res, z(j) - q.ub(j));
    if (yb(j) > 0) res = std::max(res, yb(j) * std::abs(z(j) - q.lb(j)));
    if (yb(j) < 0) res = std::max(res, -yb(j) * std::abs(z(j) - q.ub(j)));
  }
  for (int i = 0; i < m; ++i) {
    const double s = q.A.row(i).norm();
    if (s == 0) continue;
    res = std::max(res, (q.lbA(i) - Az(i)) / s);
    res = std::max(res, (Az(i) - q.ubA(i)) / s);
    if (yc(i) > 0) res = std::max(res, yc(i) * std::abs(Az(i) - q.lbA(i)));
    if (yc(i) < 0) res = std::max(res, -yc(i) * std::abs(Az(i) - q.ubA(i)));
    if (yc(i) > 0 && q.lbA(i) == -INFINITY) res = INFINITY;
    if (yc(i) < 0 && q.ubA(i) == INFINITY) res = INFINITY;
  }
  return res;
}

}  // namespace pnmpc::qp::test
