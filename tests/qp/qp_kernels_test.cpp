// The QP's own dense kernels against Eigen: the Cholesky factor by panels and the column-oriented
// triangular solves with right-hand sides that start with zeros (the reversed rows and bounds).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <limits>
#include <random>
#include <vector>

#include "pnmpc/core/qp/active_set.hpp"

namespace pnmpc::qp {
namespace {

Eigen::MatrixXd randomSpd(std::mt19937& rng, int n) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd M(n, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) M(i, j) = g(rng);
  return M * M.transpose() + n * Eigen::MatrixXd::Identity(n, n);
}

// Every panel shape: n below, at and across the panel width of 6 and the kernels' row blocks.
TEST(QpKernels, CholeskyByPanelsMatchesEigenLlt) {
  std::mt19937 rng(17);
  double worst = 0;
  for (int n = 1; n <= 90; ++n) {
    const Eigen::MatrixXd H = randomSpd(rng, n);
    const int lda = n + 3;  // a leading dimension larger than n
    Eigen::MatrixXd a = Eigen::MatrixXd::Constant(lda, n, 7.0);
    a.topRows(n) = H;
    // The strict upper triangle is not read: NaN there must not reach the factor.
    a.topRows(n).triangularView<Eigen::StrictlyUpper>().setConstant(
        std::numeric_limits<double>::quiet_NaN());
    ASSERT_TRUE(detail::choleskyLower(n, a.data(), lda)) << "n = " << n;
    const Eigen::MatrixXd L = a.topRows(n).triangularView<Eigen::Lower>();
    const Eigen::MatrixXd ref = H.llt().matrixL();
    worst = std::max(worst, (L - ref).cwiseAbs().maxCoeff() / ref.cwiseAbs().maxCoeff());
    EXPECT_TRUE(L.allFinite()) << "n = " << n;
    EXPECT_TRUE((a.bottomRows(3).array() == 7.0).all()) << "rows beyond n written, n = " << n;
  }
  EXPECT_LT(worst, 1e-13);
}

TEST(QpKernels, CholeskyRejectsANonPositivePivot) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Identity(12, 12);
  H(9, 9) = -1.0;
  EXPECT_FALSE(detail::choleskyLower(12, H.data(), 12));
  H(9, 9) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(detail::choleskyLower(12, H.data(), 12));
}

// Columns with `first` leading zeros, solved together with and without the offsets: the same
// solution as Eigen's triangular solve, and the zeros above `first` stay zero.
TEST(QpKernels, ColumnSolvesWithLeadingZerosMatchADenseSolve) {
  std::mt19937 rng(18);
  std::normal_distribution<double> g(0.0, 1.0);
  double worst = 0;
  for (int n = 1; n <= 41; ++n) {
    const Eigen::MatrixXd L = randomSpd(rng, n).llt().matrixL();
    const Eigen::VectorXd dinv = L.diagonal().cwiseInverse();
    const int count = 9;
    Eigen::MatrixXd X = Eigen::MatrixXd::Zero(n, count + 2);
    std::vector<int> cols, first;
    for (int r = 0; r < count; ++r) {
      const int c = r + 1;  // columns 0 and count + 1 are not in the batch
      const int f = std::uniform_int_distribution<int>(0, n - 1)(rng);
      for (int i = f; i < n; ++i) X(i, c) = g(rng);
      cols.push_back(c);
      first.push_back(r == 0 ? 0 : f);  // the first column: its offset 0 is valid too
    }
    X.col(0).setConstant(3.0);
    X.col(count + 1).setConstant(3.0);
    const Eigen::MatrixXd X0 = X;
    Eigen::MatrixXd Xd = X;
    detail::solveLowerInPlaceColumns(n, L.data(), n, dinv.data(), X.data(), n, cols.data(), count,
                                     first.data());
    detail::solveLowerInPlaceColumns(n, L.data(), n, dinv.data(), Xd.data(), n, cols.data(), count);
    for (int r = 0; r < count; ++r) {
      const int c = cols[r];
      const Eigen::VectorXd ref = L.triangularView<Eigen::Lower>().solve(X0.col(c));
      worst = std::max(
          worst, (X.col(c) - ref).cwiseAbs().maxCoeff() / std::max(1.0, ref.cwiseAbs().maxCoeff()));
      EXPECT_TRUE((X.col(c) - Xd.col(c)).cwiseAbs().maxCoeff() <= 1e-14 * (1 + ref.norm()))
          << "n = " << n << " column " << c;
      EXPECT_TRUE((X.col(c).head(first[r]).array() == 0.0).all()) << "n = " << n;
    }
    EXPECT_TRUE((X.col(0).array() == 3.0).all() && (X.col(count + 1).array() == 3.0).all())
        << "a column outside the batch was written, n = " << n;
  }
  EXPECT_LT(worst, 1e-12);
}

}  // namespace
}  // namespace pnmpc::qp
