// Dense kernels of the condensing and the linearisation on raw column-major storage.
//
// Why: every fixed-size Eigen product is its own template instantiation (about half a second of
// GCC front-end time each at -O3), and the condensing of one problem used a dozen of them, per
// problem type. These are plain (non-template) functions: one copy per translation unit,
// whatever the number of problems it instantiates. At the sizes of the condensing (>= 16 in two
// dimensions) Eigen takes its blocked GEMM path for fixed and dynamic sizes alike, so nothing is
// lost at run time. They never allocate (Eigen's GEMM blocks live on the stack at these sizes).
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace pnmpc::detail {

using ConstMapX = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>>;
using MapX = Eigen::Map<Eigen::MatrixXd, 0, Eigen::OuterStride<>>;

/// C (m x n, leading dimension ldc) = [C +] A B, A (m x k, lda), B (k x n, ldb).
EIGEN_DONT_INLINE inline void gemmNN(int m, int n, int k, const double* A, int lda, const double* B,
                                     int ldb, double* C, int ldc, bool accumulate) noexcept {
  if (m <= 0 || n <= 0) return;
  MapX c(C, m, n, Eigen::OuterStride<>(ldc));
  if (k <= 0) {
    if (!accumulate) c.setZero();
    return;
  }
  const ConstMapX a(A, m, k, Eigen::OuterStride<>(lda));
  const ConstMapX b(B, k, n, Eigen::OuterStride<>(ldb));
  if (accumulate)
    c.noalias() += a * b;
  else
    c.noalias() = a * b;
}

/// C (m x n, ldc) = [C +] A' B, A (k x m, lda), B (k x n, ldb).
EIGEN_DONT_INLINE inline void gemmTN(int m, int n, int k, const double* A, int lda, const double* B,
                                     int ldb, double* C, int ldc, bool accumulate) noexcept {
  if (m <= 0 || n <= 0) return;
  MapX c(C, m, n, Eigen::OuterStride<>(ldc));
  if (k <= 0) {
    if (!accumulate) c.setZero();
    return;
  }
  const ConstMapX a(A, k, m, Eigen::OuterStride<>(lda));
  const ConstMapX b(B, k, n, Eigen::OuterStride<>(ldb));
  if (accumulate)
    c.noalias() += a.transpose() * b;
  else
    c.noalias() = a.transpose() * b;
}

/// y (m) += A x, A (m x k, lda).
EIGEN_DONT_INLINE inline void gemvN(int m, int k, const double* A, int lda, const double* x,
                                    double* y) noexcept {
  if (m <= 0 || k <= 0) return;
  const ConstMapX a(A, m, k, Eigen::OuterStride<>(lda));
  Eigen::Map<Eigen::VectorXd>(y, m).noalias() += a * Eigen::Map<const Eigen::VectorXd>(x, k);
}

/// y (m) += A' x, A (k x m, lda).
EIGEN_DONT_INLINE inline void gemvT(int m, int k, const double* A, int lda, const double* x,
                                    double* y) noexcept {
  if (m <= 0 || k <= 0) return;
  const ConstMapX a(A, k, m, Eigen::OuterStride<>(lda));
  Eigen::Map<Eigen::VectorXd>(y, m).noalias() +=
      a.transpose() * Eigen::Map<const Eigen::VectorXd>(x, k);
}

/// Copies the m x n block S (lds, column-major) into D (row-major, row stride ldd) times s.
EIGEN_DONT_INLINE inline void copyToRowMajor(int m, int n, const double* S, int lds, double* D,
                                             int ldd, double s) noexcept {
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j) D[i * ldd + j] = s * S[i + j * lds];
}

/// True when all n entries are finite (vectorised; a plain sum would be a serial chain).
EIGEN_DONT_INLINE inline bool allFinite(const double* p, int n) noexcept {
  return n <= 0 || Eigen::Map<const Eigen::ArrayXd>(p, n).allFinite();
}

}  // namespace pnmpc::detail
