// Dense kernels of the condensing and the linearisation on raw column-major storage.
//
// Why: every fixed-size Eigen product is its own template instantiation (about half a second of
// GCC front-end time each at -O3), and the condensing of one problem used a dozen of them, per
// problem type. These kernels are shared by every problem type: one copy per translation unit,
// whatever the number of problems it instantiates. They are templates only through an unused
// defaulted parameter (`template <int = 0>`), so that a unit that includes this header and never
// calls them (one that uses a controller compiled elsewhere) does not instantiate Eigen's GEMM.
// At the sizes of the condensing (>= 16 in two dimensions) Eigen takes its blocked GEMM path for
// fixed and dynamic sizes alike, so nothing is lost at run time. They never allocate (Eigen's
// GEMM blocks live on the stack at these sizes).
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace pnmpc::detail {

using ConstMapX = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>>;
using MapX = Eigen::Map<Eigen::MatrixXd, 0, Eigen::OuterStride<>>;

/// C (m x n, leading dimension ldc) = [C +] A B, A (m x k, lda), B (k x n, ldb).
template <int = 0>
EIGEN_DONT_INLINE void gemmNN(int m, int n, int k, const double* A, int lda, const double* B,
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
template <int = 0>
EIGEN_DONT_INLINE void gemmTN(int m, int n, int k, const double* A, int lda, const double* B,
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
template <int = 0>
EIGEN_DONT_INLINE void gemvN(int m, int k, const double* A, int lda, const double* x,
                             double* y) noexcept {
  if (m <= 0 || k <= 0) return;
  const ConstMapX a(A, m, k, Eigen::OuterStride<>(lda));
  Eigen::Map<Eigen::VectorXd>(y, m).noalias() += a * Eigen::Map<const Eigen::VectorXd>(x, k);
}

/// y (m) += A' x, A (k x m, lda).
template <int = 0>
EIGEN_DONT_INLINE void gemvT(int m, int k, const double* A, int lda, const double* x,
                             double* y) noexcept {
  if (m <= 0 || k <= 0) return;
  const ConstMapX a(A, k, m, Eigen::OuterStride<>(lda));
  Eigen::Map<Eigen::VectorXd>(y, m).noalias() +=
      a.transpose() * Eigen::Map<const Eigen::VectorXd>(x, k);
}

/// True when all n entries are finite: sum(p * 0) is 0 unless an entry is inf or NaN. Eigen's
/// sum() is vectorised; a hand-written sum (one serial chain) or ArrayXd::allFinite() (a scalar
/// boolean reduction) cost ~10% of the whole prepare() at the aircraft size.
template <int = 0>
EIGEN_DONT_INLINE bool allFinite(const double* p, int n) noexcept {
  return n <= 0 || (Eigen::Map<const Eigen::ArrayXd>(p, n) * 0.0).sum() == 0.0;
}

}  // namespace pnmpc::detail
