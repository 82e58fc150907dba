// Central finite differences for the perception Jacobian tests.
#pragma once

#include <Eigen/Core>
#include <algorithm>

namespace pnmpc::test {

/// Central-difference Jacobian of f: R^n -> R^m at x (f takes and returns Eigen vectors).
template <int M, int N, typename F>
Eigen::Matrix<double, M, N> centralDifference(F&& f, const Eigen::Matrix<double, N, 1>& x,
                                              double h = 1e-6) {
  Eigen::Matrix<double, M, N> J;
  for (int j = 0; j < N; ++j) {
    Eigen::Matrix<double, N, 1> xp = x, xm = x;
    xp(j) += h;
    xm(j) -= h;
    J.col(j) = (f(xp) - f(xm)) / (2.0 * h);
  }
  return J;
}

/// Relative error |A - B|_F / max(|B|_F, floor).
template <typename A, typename B>
double relativeError(const A& a, const B& b, double floor = 1e-3) {
  return (a - b).norm() / std::max(b.norm(), floor);
}

}  // namespace pnmpc::test
