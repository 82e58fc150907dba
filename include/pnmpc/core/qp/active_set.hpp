// Dense active-set QP solver: min 1/2 z'Hz + h'z  s.t.  lb <= z <= ub,  lbA <= A z <= ubA.
//
// Method: the dual active-set method of Goldfarb and Idnani (Math. Prog. 27, 1983), as in
// quadprog and qpmad, in a range-space form. Why this method for pnmpc:
//  * In RTI, H and A change every step. A dual method needs only H = L L' and, per iteration,
//    one product with A (to find the most violated row) plus work on the rows that enter the
//    working set. Methods that form A H^-1 A' or A L^-T for all rows (DAQP, a primal method's
//    null-space set-up) pay O(m n^2) per new matrix pair; this one pays O(n^3/3) + O(m n).
//  * Its iterates are optimal for a relaxed problem, so it needs no feasible starting point
//    (no phase 1), and infeasibility is proven by a dual ray (a violated constraint that is a
//    non-negative combination of the working set).
//  * Warm start = rebuild the factorisation of a stored working set; hot start (only vectors
//    change) = reuse everything, O(n^2) to recompute the primal-dual point.
//
// Factorisation (invariant of the class, with q = working-set size and N = [n_1..n_q] the
// working-set normals, each signed so that constraint k reads n_k'z >= b_k):
//     H + delta I = F F',  F = P L,   F^-1 N = Q1 R,   Q1 (n x q) orthonormal columns, R upper,
// with P the permutation that reverses the order of the variables and L L' = P (H + delta I) P
// the Cholesky factor of the reversed Hessian (the "reverse Cholesky" factor F is upper
// triangular). Goldfarb-Idnani's J = F^-T [Q1 Q2] is kept implicitly: for a normal n_p,
// v = F^-1 n_p, d1 = Q1'v, w = v - Q1 d1 (= Q2 Q2'v, computed with one re-orthogonalisation when
// needed), primal step s = F^-T w (= J2 d2), dual step r = R^-1 d1, and n_p's is |w|^2. Adding a
// constraint appends the column w/|w| to Q1 and [d1; |w|] to R (O(n)); dropping one restores R
// with Givens rotations that are applied to Q1 as well. F^-1 is never formed: on this machine
// an 80x80 triangular solve with a vector takes under 1 us, forming it about 25 us, which would
// double the cost of a new H.
// Why the reversed order: a normal whose last nonzero is at column len - 1 has F^-1 n zero in
// its first n - len entries (L^-1 of a vector with n - len leading zeros keeps them), so its
// solve costs len^2 / 2 instead of n^2 / 2. The rows of condensed MPC are such prefixes (a row
// of node k depends on the inputs of nodes 0..k only; the controller's active rows reach 60 % of
// the columns on average) and so is every bound (F^-1 e_j is zero in its first n - 1 - j
// entries). rebuild() orders the working set by that length, so Q1 is zero above the start of
// its latest column and project() multiplies only the trailing rows.
//
// Scaling: rows are scaled to unit Euclidean norm (and their duals unscaled on output), so that
// tolerances are meaningful for rows of norm 7e-5 as well as 1e3.
// Singular (PSD) H: delta = psd_regularisation * max(1, max diag H) is added and the problem is
// solved by proximal-point iterations z+ = argmin f(z) + delta/2 |z - z_k|^2, each a hot start
// with the same working set; they stop when delta |z+ - z_k| is below proximal_tol, which is the
// stationarity residual of the original problem. Without singularity delta = 0 and one round.
//
// Allocation: all workspace is sized in the constructor; solve() and solveHot() allocate
// nothing and throw nothing (fixed sizes use fixed Eigen storage up to
// EIGEN_STACK_ALLOCATION_LIMIT, dynamic storage allocated at construction above it).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#include "pnmpc/core/kernels.hpp"
#include "pnmpc/core/qp/qp_types.hpp"

namespace pnmpc::qp {
namespace detail {

// Fixed storage when the matrix fits Eigen's static-allocation limit, dynamic otherwise (and for
// zero-sized fixed matrices, whose row blocks Eigen rejects).
template <typename Scalar, int Rows, int Cols, int Options>
struct MatrixStorage {
  static constexpr bool kFixed = Rows != Eigen::Dynamic && Cols != Eigen::Dynamic && Rows > 0 &&
                                 Cols > 0 &&
                                 static_cast<long>(Rows) * static_cast<long>(Cols) *
                                         static_cast<long>(sizeof(Scalar)) <=
                                     static_cast<long>(EIGEN_STACK_ALLOCATION_LIMIT);
  static constexpr int kOptions = (Cols == 1 && Rows != 1) ? Eigen::ColMajor : Options;
  using type = std::conditional_t<kFixed, Eigen::Matrix<Scalar, Rows, Cols, kOptions>,
                                  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, kOptions>>;
};

constexpr int sumSizes(int a, int b) {
  return (a == Eigen::Dynamic || b == Eigen::Dynamic) ? Eigen::Dynamic : a + b;
}

// cj[i] -= sum_p cp[p][i] f[p] for i in [j, n), over P columns at once: column j is read and
// written once instead of once per column p (the Cholesky's updates inside a panel), and the
// entries are summed in the same order as P separate axpys.
template <int P, typename Scalar>
inline void panelColumnUpdate(int j, int n, Scalar* cj, const Scalar* const* cp,
                              const Scalar* f) noexcept {
  const Scalar* c[P];
  Scalar ff[P];
  for (int p = 0; p < P; ++p) {
    c[p] = cp[p];
    ff[p] = f[p];
  }
  for (int i = j; i < n; ++i) {
    Scalar s = cj[i];
    for (int p = 0; p < P; ++p) s -= c[p][i] * ff[p];
    cj[i] = s;
  }
}

// In-place lower Cholesky factor of the leading n x n block of column-major `a` (leading
// dimension lda; the strict upper triangle is not read, and the panel updates overwrite the part
// of it inside the diagonal blocks). Left-looking by panels of kPanel (6) columns: each panel is
// first updated by all the columns to its left with one GEMM (for double the unpacked kernel of
// core/kernels.hpp, `gemmNTSub`, whose B is the panel's rows of the left columns, read in place;
// Eigen's blocked GEMM otherwise), then factorised column by column, each column updated by the
// panel's columns before it in one pass (panelColumnUpdate). Returns false at the first pivot
// that is not positive (or NaN). Why not Eigen::LLT: at the sizes of condensed MPC (n = 40-120)
// its blocked algorithm spends most of its time in calls on 16 x 16 blocks; this took half the
// time at n = 80 in session 4 (10-12 us against 15-21 us). Session 16 (Zen 2, ts2ms's 80 x 80,
// TSC cycles): 20,500-21,000 with panels of 8, a negated copy of the panel's rows for the GEMM
// and one axpy per column pair inside the panel; 14,750 now (panels of 6 fill the kernel's
// 6-column blocks; 8: 15,500, 12: 16,400), with the same round-off, bit for bit.
template <typename Scalar>
EIGEN_DONT_INLINE bool choleskyLower(int n, Scalar* a, int lda) noexcept {
  using Map =
      Eigen::Map<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>, 0, Eigen::OuterStride<>>;
  constexpr int kPanel = 6;
  for (int j0 = 0; j0 < n; j0 += kPanel) {
    const int jb = n - j0 < kPanel ? n - j0 : kPanel;
    if (j0 > 0) {
      Scalar* panel_data = a + static_cast<long>(j0) * lda + j0;
      if constexpr (std::is_same_v<Scalar, double>) {
        // panel -= left top' with top = the panel's rows of the left columns, as stored.
        pnmpc::detail::gemmNTSub(n - j0, jb, j0, a + j0, lda, a + j0, lda, panel_data, lda);
      } else {
        Map panel(panel_data, n - j0, jb, Eigen::OuterStride<>(lda));
        const Map left(a + j0, n - j0, j0, Eigen::OuterStride<>(lda));
        const Map top(a + j0, jb, j0, Eigen::OuterStride<>(lda));
        panel.noalias() -= left * top.transpose();
      }
    }
    for (int j = j0; j < j0 + jb; ++j) {
      Scalar* cj = a + static_cast<long>(j) * lda;
      const Scalar* cp[kPanel];
      Scalar f[kPanel];
      const int np = j - j0;
      for (int p = 0; p < np; ++p) {
        cp[p] = a + static_cast<long>(j0 + p) * lda;
        f[p] = cp[p][j];
      }
      pnmpc::detail::kernel::unroll<kPanel - 1>([&](auto i) {  // np = 1 .. kPanel - 1
        constexpr int kCols = decltype(i)::value + 1;
        if (np == kCols) panelColumnUpdate<kCols>(j, n, cj, cp, f);
      });
      const Scalar d = cj[j];
      if (!(d > Scalar(0))) return false;
      const Scalar r = std::sqrt(d), inv = Scalar(1) / r;
      cj[j] = r;
      for (int i = j + 1; i < n; ++i) cj[i] *= inv;
    }
  }
  return true;
}

// X(:, c) <- L^-1 X(:, c) for the columns c = cols[0..count) of column-major X (leading
// dimension ldx), L the leading n x n lower triangle of column-major L (leading dimension ld):
// forward substitution four columns of L at a time, each block applied to every right-hand side
// while it is in cache (about three times faster per vector than one solve per vector at
// n = 80, and one pass over x per four columns of L when count = 1). dinv[j] = 1 / L(j, j):
// multiplications instead of divisions (x0 .. x3 of a block depend on each other).
// first (optional): first[r] is the first entry of column cols[r] that may be nonzero (the ones
// above it are zero, and so are those of the solution): the blocks of L above it are skipped, so
// a right-hand side with s trailing nonzeros costs s^2 / 2 instead of n^2 / 2.
template <typename Scalar>
EIGEN_DONT_INLINE void solveLowerInPlaceColumns(int n, const Scalar* L, int ld, const Scalar* dinv,
                                                Scalar* X, int ldx, const int* cols, int count,
                                                const int* first = nullptr) noexcept {
  int j = 0;
  for (; j + 4 <= n; j += 4) {
    const Scalar* c0 = L + static_cast<long>(j) * ld;
    const Scalar *c1 = c0 + ld, *c2 = c1 + ld, *c3 = c2 + ld;
    const Scalar d0 = dinv[j], d1 = dinv[j + 1], d2 = dinv[j + 2], d3 = dinv[j + 3];
    for (int r = 0; r < count; ++r) {
      if (first && first[r] >= j + 4) continue;
      Scalar* x = X + static_cast<long>(cols[r]) * ldx;
      const Scalar x0 = x[j] * d0;
      const Scalar x1 = (x[j + 1] - c0[j + 1] * x0) * d1;
      const Scalar x2 = (x[j + 2] - c0[j + 2] * x0 - c1[j + 2] * x1) * d2;
      const Scalar x3 = (x[j + 3] - c0[j + 3] * x0 - c1[j + 3] * x1 - c2[j + 3] * x2) * d3;
      x[j] = x0;
      x[j + 1] = x1;
      x[j + 2] = x2;
      x[j + 3] = x3;
      for (int i = j + 4; i < n; ++i) x[i] -= c0[i] * x0 + c1[i] * x1 + c2[i] * x2 + c3[i] * x3;
    }
  }
  for (; j < n; ++j) {
    const Scalar* c = L + static_cast<long>(j) * ld;
    for (int r = 0; r < count; ++r) {
      if (first && first[r] > j) continue;
      Scalar* x = X + static_cast<long>(cols[r]) * ldx;
      const Scalar xj = x[j] * dinv[j];
      x[j] = xj;
      for (int i = j + 1; i < n; ++i) x[i] -= c[i] * xj;
    }
  }
}

// y[i, n) += (Subtract: -=) c0 x0 + c1 x1 + c2 x2 + c3 x3 over four columns c0 .. c3: packets
// with two accumulator chains, then a scalar tail. The update of lowerProduct and
// solveLowerInPlace below the block of four columns they have just used.
template <bool Subtract, typename Scalar>
inline void fourColumnUpdate(int i, int n, const Scalar* c0, const Scalar* c1, const Scalar* c2,
                             const Scalar* c3, Scalar x0, Scalar x1, Scalar x2, Scalar x3,
                             Scalar* y) noexcept {
  if constexpr (std::is_same_v<Scalar, double>) {
    using namespace Eigen::internal;
    using Pk = pnmpc::detail::kernel::Packet;
    constexpr int kP = pnmpc::detail::kernel::kP;
    const Pk p0 = pset1<Pk>(x0), p1 = pset1<Pk>(x1), p2 = pset1<Pk>(x2), p3 = pset1<Pk>(x3);
    for (; i + kP <= n; i += kP) {
      Pk a = pmul(ploadu<Pk>(c0 + i), p0);
      Pk b = pmul(ploadu<Pk>(c1 + i), p1);
      a = pmadd(ploadu<Pk>(c2 + i), p2, a);
      b = pmadd(ploadu<Pk>(c3 + i), p3, b);
      const Pk yi = ploadu<Pk>(y + i), t = padd(a, b);
      pstoreu(y + i, Subtract ? psub(yi, t) : padd(yi, t));
    }
  }
  for (; i < n; ++i) {
    const Scalar t = c0[i] * x0 + c1[i] * x1 + c2[i] * x2 + c3[i] * x3;
    y[i] = Subtract ? y[i] - t : y[i] + t;
  }
}

// y = L x for the leading n x n lower triangle of column-major L (leading dimension ld): four
// columns at a time, their diagonal block by scalars, then the rows below them
// (fourColumnUpdate). The certificate's H z through the factor (computeOutputs): 80 x 80 in
// 720 TSC cycles, where the dense H z takes 1,300 (the triangle is half the bytes; Zen 2).
template <typename Scalar>
EIGEN_DONT_INLINE void lowerProduct(int n, const Scalar* L, int ld, const Scalar* x,
                                    Scalar* y) noexcept {
  for (int i = 0; i < n; ++i) y[i] = Scalar(0);
  int j = 0;
  for (; j + 4 <= n; j += 4) {
    const Scalar* c0 = L + static_cast<long>(j) * ld;
    const Scalar *c1 = c0 + ld, *c2 = c1 + ld, *c3 = c2 + ld;
    const Scalar x0 = x[j], x1 = x[j + 1], x2 = x[j + 2], x3 = x[j + 3];
    y[j] += c0[j] * x0;
    y[j + 1] += c0[j + 1] * x0 + c1[j + 1] * x1;
    y[j + 2] += c0[j + 2] * x0 + c1[j + 2] * x1 + c2[j + 2] * x2;
    y[j + 3] += c0[j + 3] * x0 + c1[j + 3] * x1 + c2[j + 3] * x2 + c3[j + 3] * x3;
    fourColumnUpdate<false>(j + 4, n, c0, c1, c2, c3, x0, x1, x2, x3, y);
  }
  for (; j < n; ++j) {
    const Scalar* c = L + static_cast<long>(j) * ld;
    for (int i = j; i < n; ++i) y[i] += c[i] * x[j];
  }
}

// x <- L^-1 x: the above for one vector, the update of the rows below each block by
// fourColumnUpdate (80 x 80: 810-945 TSC cycles against 945-1,080 through the
// columns' kernel; Zen 2).
template <typename Scalar>
EIGEN_DONT_INLINE void solveLowerInPlace(int n, const Scalar* L, int ld, const Scalar* dinv,
                                         Scalar* x) noexcept {
  int j = 0;
  for (; j + 4 <= n; j += 4) {
    const Scalar* c0 = L + static_cast<long>(j) * ld;
    const Scalar *c1 = c0 + ld, *c2 = c1 + ld, *c3 = c2 + ld;
    const Scalar x0 = x[j] * dinv[j];
    const Scalar x1 = (x[j + 1] - c0[j + 1] * x0) * dinv[j + 1];
    const Scalar x2 = (x[j + 2] - c0[j + 2] * x0 - c1[j + 2] * x1) * dinv[j + 2];
    const Scalar x3 = (x[j + 3] - c0[j + 3] * x0 - c1[j + 3] * x1 - c2[j + 3] * x2) * dinv[j + 3];
    x[j] = x0;
    x[j + 1] = x1;
    x[j + 2] = x2;
    x[j + 3] = x3;
    fourColumnUpdate<true>(j + 4, n, c0, c1, c2, c3, x0, x1, x2, x3, x);
  }
  for (; j < n; ++j) {
    const Scalar* c = L + static_cast<long>(j) * ld;
    const Scalar xj = x[j] * dinv[j];
    x[j] = xj;
    for (int i = j + 1; i < n; ++i) x[i] -= c[i] * xj;
  }
}

// x <- U^-1 x for the leading n x n upper triangle of column-major U; backward substitution
// four columns at a time. With U = L' stored explicitly this is the L^-T solve in the same
// column-oriented form (a solve with L' read from L would need dot products: twice slower).
// dinv[j] = 1 / U(j, j): each x_j waits for the one before it, and a division's latency is
// three times a multiplication's.
template <typename Scalar>
EIGEN_DONT_INLINE void solveUpperInPlace(int n, const Scalar* U, int ld, const Scalar* dinv,
                                         Scalar* x) noexcept {
  int j = n - 1;
  for (; j >= 3; j -= 4) {
    const Scalar* c3 = U + static_cast<long>(j) * ld;
    const Scalar *c2 = c3 - ld, *c1 = c2 - ld, *c0 = c1 - ld;
    const Scalar x3 = x[j] * dinv[j];
    const Scalar x2 = (x[j - 1] - c3[j - 1] * x3) * dinv[j - 1];
    const Scalar x1 = (x[j - 2] - c3[j - 2] * x3 - c2[j - 2] * x2) * dinv[j - 2];
    const Scalar x0 = (x[j - 3] - c3[j - 3] * x3 - c2[j - 3] * x2 - c1[j - 3] * x1) * dinv[j - 3];
    x[j] = x3;
    x[j - 1] = x2;
    x[j - 2] = x1;
    x[j - 3] = x0;
    for (int i = 0; i < j - 3; ++i) x[i] -= c0[i] * x0 + c1[i] * x1 + c2[i] * x2 + c3[i] * x3;
  }
  for (; j >= 0; --j) {
    const Scalar* c = U + static_cast<long>(j) * ld;
    const Scalar xj = x[j] * dinv[j];
    x[j] = xj;
    for (int i = 0; i < j; ++i) x[i] -= c[i] * xj;
  }
}

// out[r] = |row r|^2 over the first len entries of `rows` (<= 4) rows of a row-major block
// (leading dimension ld). For double and four rows: one pass with four packet accumulators,
// the rows interleaved, so that the four reductions overlap (row by row, each norm waited for
// its own chain of additions). The sum may overflow to inf for entries above 1e154: the caller
// then falls back to a stable norm.
template <typename Scalar>
inline void groupSquaredNorms(const Scalar* a, long ld, int rows, int len, Scalar* out) noexcept {
  if constexpr (std::is_same_v<Scalar, double>) {
    if (rows == 4) {
      using namespace Eigen::internal;
      using Pk = pnmpc::detail::kernel::Packet;
      constexpr int kP = pnmpc::detail::kernel::kP;
      const double *a0 = a, *a1 = a + ld, *a2 = a + 2 * ld, *a3 = a + 3 * ld;
      Pk s0 = pset1<Pk>(0.0), s1 = s0, s2 = s0, s3 = s0;
      int t = 0;
      for (; t + kP <= len; t += kP) {
        const Pk x0 = ploadu<Pk>(a0 + t), x1 = ploadu<Pk>(a1 + t);
        const Pk x2 = ploadu<Pk>(a2 + t), x3 = ploadu<Pk>(a3 + t);
        s0 = pmadd(x0, x0, s0);
        s1 = pmadd(x1, x1, s1);
        s2 = pmadd(x2, x2, s2);
        s3 = pmadd(x3, x3, s3);
      }
      out[0] = predux(s0);
      out[1] = predux(s1);
      out[2] = predux(s2);
      out[3] = predux(s3);
      for (; t < len; ++t) {
        out[0] += a0[t] * a0[t];
        out[1] += a1[t] * a1[t];
        out[2] += a2[t] * a2[t];
        out[3] += a3[t] * a3[t];
      }
      return;
    }
  }
  using DynRow = Eigen::Matrix<Scalar, 1, Eigen::Dynamic>;
  for (int r = 0; r < rows; ++r) out[r] = Eigen::Map<const DynRow>(a + r * ld, len).squaredNorm();
}

// Index of the lowest set bit of a nonzero mask.
inline int lowestSetBit(unsigned mask) noexcept {
#if defined(__GNUC__) || defined(__clang__)
  return __builtin_ctz(mask);
#else
  int i = 0;
  while (!(mask & 1u)) {
    mask >>= 1;
    ++i;
  }
  return i;
#endif
}

// Four doubles per packet: AVX's packet, or AVX-512's half packet; with neither (SSE, NEON) the
// half packet holds two and scaleRegularGroup leaves the rows to the scalar path.
template <bool FullIsFour>
struct PacketOfFour {
  using type = pnmpc::detail::kernel::Packet;
};
template <>
struct PacketOfFour<false> {
  using type = pnmpc::detail::kernel::HalfPacket;
};

// True when one of the eight entries from a is nonzero (-0.0 is zero): their bits OR-ed, a
// reduction without branches that vectorises.
template <typename Scalar>
inline bool anyNonzero8(const Scalar* a) noexcept {
  if constexpr (std::is_same_v<Scalar, double> || std::is_same_v<Scalar, float>) {
    using Bits = std::conditional_t<std::is_same_v<Scalar, double>, std::uint64_t, std::uint32_t>;
    Bits acc = 0;
    for (int k = 0; k < 8; ++k) {
      Bits b;
      std::memcpy(&b, a + k, sizeof b);
      acc |= b;
    }
    return Bits(acc << 1) != 0;  // the sign bit dropped
  } else {
    bool nz = false;
    for (int k = 0; k < 8; ++k) nz |= a[k] != Scalar(0);
    return nz;
  }
}

// out = A z for row-major A (leading dimension ld) whose rows 4g .. 4g + 3 are zero beyond
// column len4[g]: four rows at a time, one packet of z shared by the four. Condensed MPC rows
// are block lower triangular in this sense (a row of node k depends on the inputs of nodes
// 0..k only), and skipping the zeros halves the product: ts2ms 0.95 against 1.46 µs for Eigen's
// dense GEMV, which is the L2-bandwidth bound of the hot start (updateAz() runs once or twice
// per hot solve). Packet loads read at most up to len4[g] (never past a row), a scalar tail does
// the rest.
template <typename Scalar>
EIGEN_DONT_INLINE void rowPrefixProduct(int m, const Scalar* A, long ld, const int* len4,
                                        const Scalar* z, Scalar* out) noexcept {
  int r = 0;
  for (int g = 0; r + 4 <= m; r += 4, ++g)
    pnmpc::detail::kernel::dot4(len4[g], A + r * ld, ld, z, out + r);
  for (int g = m / 4; r < m; ++r) {  // the last m % 4 rows: group g's length
    const Scalar* a = A + r * ld;
    Scalar t = 0;
    for (int j = 0; j < len4[g]; ++j) t += a[j] * z[j];
    out[r] = t;
  }
}

}  // namespace detail

template <int NV = Eigen::Dynamic, int NC = Eigen::Dynamic, typename Scalar = double>
class ActiveSetQp {
 public:
  static constexpr int kNumVars = NV;
  static constexpr int kNumRows = NC;
  static constexpr int kNumConstraints = detail::sumSizes(NV, NC);
  using Vector = Eigen::Matrix<Scalar, NV, 1>;
  using RowVector = Eigen::Matrix<Scalar, NC, 1>;
  using ConstraintVector = Eigen::Matrix<Scalar, kNumConstraints, 1>;
  using WorkingSet = Eigen::Matrix<int, kNumConstraints, 1>;
  using SquareMatrix = typename detail::MatrixStorage<Scalar, NV, NV, Eigen::ColMajor>::type;
  using RowMatrix = typename detail::MatrixStorage<Scalar, NC, NV, Eigen::RowMajor>::type;
  using CacheMatrix = typename detail::MatrixStorage<Scalar, NV, NC, Eigen::ColMajor>::type;
  /// Normals projected together by rebuild(): one packet of rows, in blocks only with 8-double
  /// (AVX-512) packets. With AVX2 packets the blocks made the quad's step 1.06x longer (and
  /// session 12's 1.04-1.06x on the Zen 2): there rebuild() projects one normal at a time.
  static constexpr int kRebuildBlock = 8;
  static constexpr bool kBlockRebuild =
      std::is_same_v<Scalar, double> && pnmpc::detail::kernel::kP == kRebuildBlock;
  using BlockMatrix =
      typename detail::MatrixStorage<Scalar, kRebuildBlock, NV, Eigen::ColMajor>::type;

  /// Working-set codes, per bound then per row.
  static constexpr int kLower = -1, kInactive = 0, kUpper = 1, kEquality = 2;
  static_assert(kInactive == 0, "sanitiseWorkingSet() finds the active codes by OR-ing them");

  explicit ActiveSetQp(int nv = NV, int nc = NC, const QpSettings& settings = {})
      : n_(nv), m_(nc), settings_(settings) {
    if (n_ < 1 || m_ < 0 || (NV != Eigen::Dynamic && n_ != NV) ||
        (NC != Eigen::Dynamic && m_ != NC)) {
      n_ = NV == Eigen::Dynamic ? 1 : NV;
      m_ = NC == Eigen::Dynamic ? 0 : NC;
      sizes_ok_ = false;
    }
    const int n = n_, m = m_;
    H_.setZero(n, n);
    L_.setZero(n, n);
    Lt_.setZero(n, n);
    Ldinv_.setZero(n);
    Rdinv_.setZero(n);
    Q_.setZero(n, n);
    R_.setZero(n, n);
    A_.setZero(m, n);
    row_scale_.setZero(m);
    group_len_.setZero(m);
    copy_len_.setZero(m);
    bound_scale_.setOnes(m);
    row_cache_.setZero(n, m);
    row_cached_.setZero(m);
    batch_.setZero(m);
    batch_first_.setZero(m);
    Vt_.setZero(kRebuildBlock, n);
    Dt_.setZero(kRebuildBlock, n);
    D2t_.setZero(kRebuildBlock, n);
    order_.setZero(n + m);
    h_.setZero(n);
    h_eff_.setZero(n);
    lb_.setZero(n);
    ub_.setZero(n);
    lbA_.setZero(m);
    ubA_.setZero(m);
    z_.setZero(n);
    z_pre_.setZero(n);
    z_prev_.setZero(n);
    Az_.setZero(m);
    yb_.setZero(n);
    yc_.setZero(m);
    v_.setZero(n);
    w_.setZero(n);
    s_.setZero(n);
    d1_.setZero(n);
    r_.setZero(n);
    u_.setZero(n);
    tmp_.setZero(n);
    tmp2_.setZero(n);
    res_.setZero(n);
    dz_.setZero(n);
    du_.setZero(n);
    active_.setZero(n);
    active_sign_.setZero(n);
    ws_.setZero(n + m);
    in_set_.setZero(n + m);
    lo_thr_.setZero(n + m);
    hi_thr_.setZero(n + m);
  }

  const QpSettings& settings() const noexcept { return settings_; }
  QpSettings& settings() noexcept { return settings_; }
  int numVariables() const noexcept { return n_; }
  int numRows() const noexcept { return m_; }

  /// New H and A (factorised here). Warm-starts from the stored working set (last solve or
  /// setWorkingSet()) when there is one, else cold. H: only the lower triangle is read.
  template <typename DH, typename Dh, typename DA, typename Dlb, typename Dub, typename DlbA,
            typename DubA>
  QpStatus solve(const Eigen::MatrixBase<DH>& H, const Eigen::MatrixBase<Dh>& h,
                 const Eigen::MatrixBase<DA>& A, const Eigen::MatrixBase<Dlb>& lb,
                 const Eigen::MatrixBase<Dub>& ub, const Eigen::MatrixBase<DlbA>& lbA,
                 const Eigen::MatrixBase<DubA>& ubA) noexcept {
    const auto t0 = Clock::now();
    const QpStatus st = loadProblem(H, h, A, lb, ub, lbA, ubA, t0);
    if (st != QpStatus::Optimal) return finish(st, t0);
    return retryCold(finish(run(/*reuse_factor=*/false), t0), t0);
  }

  /// solve() without the solve: takes H, A and the vectors, factorises H and the stored working
  /// set (as solve() would start), and stops there. The next solveHot(), with the vectors it is
  /// given, then solves from these factors as from those of a solve(): the working-set changes
  /// are all its own. Returns Optimal when the factors are ready (there is no solution yet:
  /// primal() and the duals are those of no problem until that solveHot()), else the status
  /// solve() would have returned for these matrices (InvalidInput, NumericalFailure).
  /// For a real-time iteration whose preparation phase is to leave the feedback phase only the
  /// vectors: solve() then solveHot() solves twice (the second from the first's working set);
  /// factor() then solveHot() once.
  template <typename DH, typename Dh, typename DA, typename Dlb, typename Dub, typename DlbA,
            typename DubA>
  QpStatus factor(const Eigen::MatrixBase<DH>& H, const Eigen::MatrixBase<Dh>& h,
                  const Eigen::MatrixBase<DA>& A, const Eigen::MatrixBase<Dlb>& lb,
                  const Eigen::MatrixBase<Dub>& ub, const Eigen::MatrixBase<DlbA>& lbA,
                  const Eigen::MatrixBase<DubA>& ubA) noexcept {
    const auto t0 = Clock::now();
    const QpStatus st = loadProblem(H, h, A, lb, ub, lbA, ubA, t0);
    if (st != QpStatus::Optimal) return finish(st, t0);
    rebuild();
    syncWorkingSetCodes();
    // No point yet: the first proximal centre of the next solveHot() is the origin (as a
    // solve()'s), not a solution of another problem.
    z_.setZero();
    z_pre_.setZero();
    az_stale_ = true;
    info_.status = QpStatus::Optimal;
    info_.rows_referenced = a_ref_ != nullptr;
    info_.solve_time_us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    return QpStatus::Optimal;
  }

  /// Hot start: H and A of the last solve() or factor(); h and all bounds may change. Reuses the
  /// Cholesky factor and, when the working set is still valid, its QR factor.
  template <typename Dh, typename Dlb, typename Dub, typename DlbA, typename DubA>
  QpStatus solveHot(const Eigen::MatrixBase<Dh>& h, const Eigen::MatrixBase<Dlb>& lb,
                    const Eigen::MatrixBase<Dub>& ub, const Eigen::MatrixBase<DlbA>& lbA,
                    const Eigen::MatrixBase<DubA>& ubA) noexcept {
    const auto t0 = Clock::now();
    start_ = t0;
    resetInfo();
    if (!has_factor_) return finish(QpStatus::InvalidInput, t0);
    QpStatus st = loadVectors(h, lb, ub, lbA, ubA);
    if (st != QpStatus::Optimal) return finish(st, t0);
    info_.warm_started = has_ws_;
    if (!has_ws_) ws_.setZero();
    const bool unchanged = sanitiseWorkingSet();
    return retryCold(finish(run(/*reuse_factor=*/unchanged && qr_valid_), t0), t0);
  }

  /// Primal solution z.
  const Vector& primal() const noexcept { return z_; }
  /// Bound multipliers yb and row multipliers yc with H z + h = yb + A' yc, y > 0 at an active
  /// lower bound, y < 0 at an active upper bound (rows in the caller's scaling).
  const Vector& dualBounds() const noexcept { return yb_; }
  const RowVector& dualRows() const noexcept { return yc_; }
  const QpInfo& info() const noexcept { return info_; }

  /// Working set after the last solve: kLower, kInactive, kUpper or kEquality per bound then row.
  const WorkingSet& workingSet() const noexcept { return ws_; }
  /// Warm start the next solve()/solveHot() from a user's working set (entries other than the
  /// four codes count as inactive). Dependent or now-invalid entries are dropped by the solver.
  template <typename D>
  bool setWorkingSet(const Eigen::MatrixBase<D>& ws) noexcept {
    if (ws.size() != n_ + m_) return false;
    for (int i = 0; i < n_ + m_; ++i) {
      const int c = ws(i);
      ws_(i) = (c == kLower || c == kUpper || c == kEquality) ? c : kInactive;
    }
    has_ws_ = true;
    qr_valid_ = false;
    return true;
  }
  /// After the solver was copied along with the matrix whose rows it reads in place
  /// (QpInfo::rows_referenced): reads them from A, which must hold the same rows, from now on.
  /// Returns false (and changes nothing) when the rows are not referenced or A does not fit.
  template <typename DA>
  bool rebindRows(const Eigen::MatrixBase<DA>& A) noexcept {
    if constexpr ((int(DA::Flags) & Eigen::RowMajorBit) &&
                  (int(DA::Flags) & Eigen::DirectAccessBit) &&
                  int(DA::InnerStrideAtCompileTime) == 1) {
      if (!a_ref_ || A.rows() != m_ || A.cols() != n_) return false;
      a_ref_ = A.derived().data();
      a_ref_ld_ = long(A.derived().outerStride());
      return true;
    } else {
      return false;
    }
  }
  /// Declares the rows of the A of the next solve() (one solve only; with
  /// QpSettings::reference_unit_rows and a row-major A read in place): row i is zero beyond its
  /// first lengths[i] entries and has unit Euclidean norm, or is a zero row when lengths[i] is
  /// 0. The solver then takes the lengths and scales as given instead of reading A for them (a
  /// pass over its rows: 12,200 TSC cycles for the quad's predictive QP, 412 x 80, Zen 2). The
  /// caller answers for it: a length may be an upper bound (the products are then longer, not
  /// wrong), but never shorter than the row, and the rows must be finite (a non-finite row value
  /// makes the result NumericalFailure, never Optimal); rows that are not unit but declared so
  /// are solved as given, only the tolerances are then not relative to their norms. Lengths
  /// outside [0, n] make the solver read A as without the declaration. `lengths` (m entries)
  /// must stay valid until that solve() returns. The condensing's rows are unit or zero by
  /// construction and it knows their lengths (Condensing::row_length).
  void declareRows(const int* lengths) noexcept { declared_len_ = lengths; }
  /// Forget the working set: the next solve starts cold.
  void resetWorkingSet() noexcept {
    ws_.setZero();
    has_ws_ = false;
    qr_valid_ = false;
  }

 private:
  using Clock = std::chrono::steady_clock;
  using IntVector = Eigen::Matrix<int, NV, 1>;
  using SignVector = Eigen::Matrix<signed char, NV, 1>;
  static constexpr Scalar kInf = std::numeric_limits<Scalar>::infinity();
  static constexpr int kSkipped = 2;  // in_set_: implied by the working set, not a candidate

  // ---- data loading -------------------------------------------------------------------------
  // solve()'s and factor()'s common start: checks and copies H (mirrored from its lower
  // triangle), scales A's rows, loads the vectors, factorises H and makes the stored working
  // set (or an empty one) consistent with the bounds. Optimal when all of it succeeded.
  template <typename DH, typename Dh, typename DA, typename Dlb, typename Dub, typename DlbA,
            typename DubA>
  QpStatus loadProblem(const Eigen::MatrixBase<DH>& H, const Eigen::MatrixBase<Dh>& h,
                       const Eigen::MatrixBase<DA>& A, const Eigen::MatrixBase<Dlb>& lb,
                       const Eigen::MatrixBase<Dub>& ub, const Eigen::MatrixBase<DlbA>& lbA,
                       const Eigen::MatrixBase<DubA>& ubA, Clock::time_point t0) noexcept {
    start_ = t0;
    resetInfo();
    has_factor_ = false;
    const int* declared = declared_len_;  // declareRows(): for this solve only
    declared_len_ = nullptr;
    if (!sizes_ok_ || H.rows() != n_ || H.cols() != n_ || A.rows() != m_ ||
        (m_ > 0 && A.cols() != n_)) {
      return QpStatus::InvalidInput;
    }
    H_ = H;
    if constexpr (std::is_same_v<Scalar, double>) {
      if (!pnmpc::detail::allFinite(H_.data(), n_ * n_)) return QpStatus::InvalidInput;
    } else if (!((H_.array() * Scalar(0)).sum() == Scalar(0))) {
      return QpStatus::InvalidInput;
    }
    H_.template triangularView<Eigen::StrictlyUpper>() = H_.transpose();  // H from its lower part
    if (!scaleRows(A, declared)) return QpStatus::InvalidInput;
    QpStatus st = loadVectors(h, lb, ub, lbA, ubA);
    if (st != QpStatus::Optimal) return st;
    st = factorise();
    if (st != QpStatus::Optimal) return st;
    has_factor_ = true;
    info_.warm_started = has_ws_;
    if (!has_ws_) ws_.setZero();
    sanitiseWorkingSet();
    return QpStatus::Optimal;
  }

  template <typename Dh, typename Dlb, typename Dub, typename DlbA, typename DubA>
  QpStatus loadVectors(const Eigen::MatrixBase<Dh>& h, const Eigen::MatrixBase<Dlb>& lb,
                       const Eigen::MatrixBase<Dub>& ub, const Eigen::MatrixBase<DlbA>& lbA,
                       const Eigen::MatrixBase<DubA>& ubA) noexcept {
    if (h.size() != n_ || lb.size() != n_ || ub.size() != n_ || lbA.size() != m_ ||
        ubA.size() != m_) {
      return QpStatus::InvalidInput;
    }
    h_ = h;
    lb_ = lb;
    ub_ = ub;
    lbA_ = lbA;
    ubA_ = ubA;
    // h finite: sum(0 h) = 0 (an Inf or NaN makes it NaN).
    if (!((h_.array() * Scalar(0)).sum() == Scalar(0))) return QpStatus::InvalidInput;
    return prepareBounds() ? QpStatus::Optimal : QpStatus::InvalidInput;
  }

  // One pass over the bounds, one over the rows' bounds, after they were copied in (the rows'
  // scales are those of the last scaleRows()): false for bounds that hold for no z. Bounds:
  // lo <= hi, lo < +inf and hi > -inf all hold iff hi - lo >= 0 (false for a NaN and for equal
  // infinite bounds; hi - lo is -inf for lo = +inf or hi = -inf). The pass also scales the rows'
  // bounds to the rows of A_ (bound_scale_), sets the violation thresholds
  // lo - tol max(1, |lo|) and hi + tol max(1, |hi|) (infinite bounds give infinite thresholds)
  // and the extremes that sanitiseWorkingSet() and run() test. On packets, without branches:
  // two passes where there were eleven (docs/qp.md, session 17).
  bool prepareBounds() noexcept {
    const Scalar tol = Scalar(settings_.feasibility_tol);
    BoundsPass vars, rows;
    boundsPass(n_, lb_.data(), ub_.data(), nullptr, lo_thr_.data(), hi_thr_.data(), tol, vars);
    boundsPass(m_, lbA_.data(), ubA_.data(), bound_scale_.data(), lo_thr_.data() + n_,
               hi_thr_.data() + n_, tol, rows);
    row_lo_max_ = rows.lo_max;
    row_hi_min_ = rows.hi_min;
    tight_ = !(vars.gap > 0) || !(rows.gap > 0);  // also for a NaN (inf - inf after the scaling)
    return vars.ok && rows.ok;
  }
  struct BoundsPass {
    bool ok = true;  // hi - lo >= 0 everywhere (before the scaling)
    Scalar gap = kInf, lo_max = -kInf, hi_min = kInf;  // min(hi - lo) (NaN if one is), after it
  };
  // The pass of prepareBounds() over count bounds lo, hi (scaled in place by scale, if given).
  static void boundsPass(int count, Scalar* lo, Scalar* hi, const Scalar* scale, Scalar* lt,
                         Scalar* ht, Scalar tol, BoundsPass& out) noexcept {
    int i = 0;
    if constexpr (std::is_same_v<Scalar, double>) {
      using namespace Eigen::internal;
      using Pk = pnmpc::detail::kernel::Packet;
      constexpr int kP = pnmpc::detail::kernel::kP;
      const Pk one = pset1<Pk>(1.0), zero = pset1<Pk>(0.0), ptol = pset1<Pk>(tol);
      Pk ok = one, gap = pset1<Pk>(kInf), lo_max = pset1<Pk>(-kInf), hi_min = gap;
      Pk gap_nan = one;  // 0 once a scaled gap is NaN
      for (; i + kP <= count; i += kP) {
        Pk l = ploadu<Pk>(lo + i), u = ploadu<Pk>(hi + i);
        ok = pmin(ok, pand(pcmp_le(zero, psub(u, l)), one));  // 0 for hi - lo < 0 or NaN
        if (scale != nullptr) {
          const Pk sc = ploadu<Pk>(scale + i);
          l = pmul(l, sc);
          u = pmul(u, sc);
          pstoreu(lo + i, l);
          pstoreu(hi + i, u);
        }
        pstoreu(lt + i, psub(l, pmul(ptol, pmax(pabs(l), one))));
        pstoreu(ht + i, padd(u, pmul(ptol, pmax(pabs(u), one))));
        const Pk ds = psub(u, l);
        gap_nan = pmin(gap_nan, pand(pcmp_eq(ds, ds), one));
        gap = pmin(gap, ds);
        lo_max = pmax(lo_max, l);
        hi_min = pmin(hi_min, u);
      }
      out.ok = predux_min(ok) == 1.0;
      out.gap = predux_min(gap_nan) == 1.0 ? predux_min(gap) : Scalar(NAN);
      out.lo_max = predux_max(lo_max);
      out.hi_min = predux_min(hi_min);
    }
    for (; i < count; ++i) {
      Scalar l = lo[i], u = hi[i];
      out.ok = out.ok && u - l >= Scalar(0);
      if (scale != nullptr) {
        l *= scale[i];
        u *= scale[i];
        lo[i] = l;
        hi[i] = u;
      }
      lt[i] = l - tol * std::max(std::abs(l), Scalar(1));
      ht[i] = u + tol * std::max(std::abs(u), Scalar(1));
      const Scalar ds = u - l;
      out.gap = ds == ds ? std::min(out.gap, ds) : Scalar(NAN);
      out.lo_max = std::max(out.lo_max, l);
      out.hi_min = std::min(out.hi_min, u);
    }
  }

  // A_ = D A with D = diag(1 / |a_i|) (zero rows stay zero); bound_scale_ for prepareBounds().
  // Returns false when A has a non-finite entry. A row-major A with direct access (the
  // condensing's) is read once: the group lengths of findRowLengths are found on A itself first,
  // then only the columns before them are normed and copied, and of A_'s columns beyond them
  // only those the last solve wrote are cleared (A_ is zero beyond group_len_ between solves).
  // The condensing's A is block lower triangular, about half zeros (docs/qp.md).
  template <typename DA>
  bool scaleRows(const Eigen::MatrixBase<DA>& A, const int* declared = nullptr) noexcept {
    zero_rows_ = 0;
    if constexpr (DA::RowsAtCompileTime == 0) {
      return true;  // no rows (Eigen rejects row blocks of zero-row fixed matrices)
    } else if constexpr ((int(DA::Flags) & Eigen::RowMajorBit) &&
                         (int(DA::Flags) & Eigen::DirectAccessBit) &&
                         int(DA::InnerStrideAtCompileTime) == 1) {
      const Scalar* src = A.derived().data();
      const long lds = long(A.derived().outerStride());
      a_ref_ = nullptr;
      if (settings_.reference_unit_rows &&
          (referenceDeclaredRows(src, lds, declared) || referenceUnitRows(src, lds)))
        return true;
      Scalar* dst = A_.data();
      const long ldd = long(A_.outerStride());
      using DynRow = Eigen::Matrix<Scalar, 1, Eigen::Dynamic>;
      long area = 0;
      for (int g = 0; 4 * g < m_; ++g) {
        const int r0 = 4 * g, rows = std::min(4, m_ - r0);
        const int len = groupLength(src + r0 * lds, lds, rows);
        const int old = copy_len_(g);
        Scalar norm2[4];
        detail::groupSquaredNorms(src + r0 * lds, lds, rows, len, norm2);
        if (rows == 4 &&
            scaleRegularGroup(r0, norm2, src + r0 * lds, lds, dst + r0 * ldd, ldd, len, old)) {
          group_len_(g) = copy_len_(g) = len;
          area += 4L * len;
          continue;
        }
        for (int r = r0; r < r0 + rows; ++r) {
          const Eigen::Map<const DynRow> a(src + r * lds, len);
          Eigen::Map<DynRow> d(dst + r * ldd, std::max(len, old));
          Scalar nrm = std::sqrt(norm2[r - r0]);
          if (!std::isfinite(nrm) && !rowNorm(a, nrm)) {
            group_len_(g) = copy_len_(g) = std::max(len, old);  // A_ zero beyond copy_len_
            return false;
          }
          storeScaledRow(r, nrm, a, d.head(len));
          if (old > len) d.tail(old - len).setZero();
        }
        group_len_(g) = copy_len_(g) = len;
        area += 4L * len;
      }
      setPrefixRows(area);
      return true;
    } else {
      // Every row is checked before A_ is written (its zeros beyond group_len_ must survive a
      // rejected A).
      for (int i = 0; i < m_; ++i)
        if (!rowNorm(A.row(i), row_scale_(i))) return false;
      for (int i = 0; i < m_; ++i) storeScaledRow(i, row_scale_(i), A.row(i), A_.row(i));
      a_ref_ = nullptr;
      findRowLengths();
      copy_len_ = group_len_;
      return true;
    }
  }

  // QpSettings::reference_unit_rows: when every row of the row-major src has a squared norm
  // within kUnitRowTol of 1 or is exactly zero, the solver reads src in place (a_ref_) with scales
  // 1, and 0 for the zero rows (as storeScaledRow gives them), and this returns true. Otherwise it
  // returns false and src is copied: the copy then rewrites the group lengths and scales this
  // may have set (A_ itself is untouched here: copy_len_ describes it). One pass over the rows'
  // prefixes without writes: for the quad's predictive QP (412 rows, Zen 2) 12,200 cycles
  // against 21,300 for the copy (docs/qp.md, "Rows read in place").
  bool referenceUnitRows(const Scalar* src, long lds) noexcept {
    if (m_ == 0 || src == nullptr) return false;  // no rows: nothing to read
    long area = 0;
    for (int g = 0; 4 * g < m_; ++g) {
      const int r0 = 4 * g, rows = std::min(4, m_ - r0);
      const int len = groupLength(src + r0 * lds, lds, rows);
      Scalar norm2[4];
      detail::groupSquaredNorms(src + r0 * lds, lds, rows, len, norm2);
      for (int k = 0; k < rows; ++k) {
        const bool zero = norm2[k] == Scalar(0);
        if (!zero && !(std::abs(norm2[k] - Scalar(1)) <= Scalar(kUnitRowTol))) {
          zero_rows_ = 0;
          return false;
        }
        referenceRow(r0 + k, zero);
      }
      group_len_(g) = len;
      area += 4L * len;
    }
    referenceRows(src, lds, area);
    return true;
  }

  // declareRows(): the lengths and scales as declared, A read in place; false (nothing changed)
  // without a declaration or with a length outside [0, n]. O(m): A is not read.
  bool referenceDeclaredRows(const Scalar* src, long lds, const int* lengths) noexcept {
    if (lengths == nullptr || m_ == 0 || src == nullptr) return false;
    for (int i = 0; i < m_; ++i)
      if (lengths[i] < 0 || lengths[i] > n_) return false;
    long area = 0;
    for (int g = 0; 4 * g < m_; ++g) {
      const int r0 = 4 * g, rows = std::min(4, m_ - r0);
      int len = 0;
      for (int k = 0; k < rows; ++k) {
        referenceRow(r0 + k, lengths[r0 + k] == 0);
        len = std::max(len, lengths[r0 + k]);
      }
      group_len_(g) = len;
      area += 4L * len;
    }
    referenceRows(src, lds, area);
    return true;
  }

  // A row read in place: scale 1, or 0 for a zero row (as storeScaledRow gives them).
  void referenceRow(int r, bool zero) noexcept {
    zero_rows_ += zero ? 1 : 0;
    row_scale_(r) = zero ? Scalar(0) : Scalar(1);
    bound_scale_(r) = Scalar(1);
  }
  // The caller's rows are read in place from now on; `area` entries of their prefixes.
  void referenceRows(const Scalar* src, long lds, long area) noexcept {
    setPrefixRows(area);
    a_ref_ = src;
    a_ref_ld_ = lds;
  }

  // The rows the solver reads: the caller's (reference_unit_rows) or the scaled copy A_.
  const Scalar* rowData() const noexcept { return a_ref_ ? a_ref_ : A_.data(); }
  long rowStride() const noexcept { return a_ref_ ? a_ref_ld_ : long(A_.outerStride()); }
  using ConstRowMap = Eigen::Map<const Eigen::Matrix<Scalar, 1, Eigen::Dynamic>>;
  ConstRowMap rowOf(int i, int len) const noexcept {
    return ConstRowMap(rowData() + static_cast<long>(i) * rowStride(), len);
  }

  // Rows r0 .. r0 + 3 of the scaled copy at once when all four norms are finite and above
  // kZeroRowNorm (else false, nothing written: the caller takes them one by one): the four
  // scales with one packet square root and division, the rows scaled on interleaved packets, the
  // zeros of the last copy beyond len (up to old) restored. Row by row, the latencies of each
  // row's square root and division and Eigen's set-up of a dynamic-size assignment made about
  // 80 cycles per row, whatever its length (the condensed quad has 412 rows).
  bool scaleRegularGroup(int r0, const Scalar* norm2, const Scalar* src, long lds, Scalar* dst,
                         long ldd, int len, int old) noexcept {
    using Pk = detail::PacketOfFour<pnmpc::detail::kernel::kP == 4>::type;
    if constexpr (!std::is_same_v<Scalar, double> || int(sizeof(Pk) / sizeof(double)) != 4) {
      return false;
    } else {
      using namespace Eigen::internal;
      constexpr int kP = 4;
      const Pk nrm = psqrt(ploadu<Pk>(norm2));
      alignas(32) double nr[4];
      pstore(nr, nrm);
      for (int k = 0; k < 4; ++k)
        if (!(nr[k] > kZeroRowNorm) || !(nr[k] <= std::numeric_limits<double>::max())) return false;
      const Pk inv = pdiv(pset1<Pk>(1.0), nrm);
      pstoreu(row_scale_.data() + r0, inv);
      pstoreu(bound_scale_.data() + r0, inv);
      alignas(32) double iv[4];
      pstore(iv, inv);
      for (int k = 0; k < 4; ++k) {
        const double* a = src + k * lds;
        double* d = dst + k * ldd;
        const Pk sk = pset1<Pk>(iv[k]);
        int t = 0;
        for (; t + kP <= len; t += kP) pstoreu(d + t, pmul(sk, ploadu<Pk>(a + t)));
        for (; t < len; ++t) d[t] = iv[k] * a[t];
        for (; t < old; ++t) d[t] = 0.0;
      }
      return true;
    }
  }

  // nrm = |a| (stableNorm when the plain norm overflows); false when a has a non-finite entry.
  template <typename Row>
  static bool rowNorm(const Row& a, Scalar& nrm) noexcept {
    nrm = a.norm();
    if (std::isfinite(nrm)) return true;
    if (!((a.array() * Scalar(0)).sum() == Scalar(0))) return false;
    nrm = a.stableNorm();
    return true;
  }

  // Row r of the scaled copy: d = a / nrm and its scales, or a zero row (0 in [lbA, ubA] is
  // checked, never active) when nrm <= kZeroRowNorm.
  template <typename Src, typename Dst>
  void storeScaledRow(int r, Scalar nrm, const Src& a, Dst&& d) noexcept {
    if (nrm <= Scalar(kZeroRowNorm)) {
      ++zero_rows_;
      row_scale_(r) = 0;
      bound_scale_(r) = 1;
      d.setZero();
    } else {
      row_scale_(r) = Scalar(1) / nrm;
      bound_scale_(r) = row_scale_(r);
      d = row_scale_(r) * a;
    }
  }

  // Length of the `rows` (<= 4) rows from a (row stride ld): past the last column where one of
  // them is nonzero, in steps of eight columns from n (at most 7 zeros too many, and packet loops
  // without a scalar tail). Scanned from the end eight columns at a time by OR-ing the entries'
  // bits (a branch-free reduction the compiler vectorises; -0.0 counts as zero, NaN and Inf do
  // not).
  int groupLength(const Scalar* a, long ld, int rows) const noexcept {
    int len = n_;
    while (len >= 8) {
      bool nz = false;
      for (int k = 0; k < rows; ++k) nz |= detail::anyNonzero8(a + k * ld + len - 8);
      if (nz) break;
      len -= 8;
    }
    if (len < 8) {  // the first columns of n % 8 (or n < 8): one by one
      while (len > 0) {
        bool nz = false;
        for (int k = 0; k < rows; ++k) nz |= a[k * ld + len - 1] != Scalar(0);
        if (nz) break;
        --len;
      }
    }
    return len;
  }

  // Length of every group of four rows of A_ (groupLength): the products with A_ skip the zeros
  // beyond it when that saves a fifth of the work (ts2ms 2.0 µs).
  void findRowLengths() noexcept {
    const Scalar* base = A_.data();
    const long ld = long(A_.outerStride());
    long area = 0;
    for (int g = 0; 4 * g < m_; ++g) {
      const int r0 = 4 * g, rows = std::min(4, m_ - r0);
      const int len = groupLength(base + r0 * ld, ld, rows);
      group_len_(g) = len;
      area += 4L * len;
    }
    setPrefixRows(area);
  }

  // ---- factorisation of H -------------------------------------------------------------------
  QpStatus factorise() noexcept;

  // ---- constraint helpers -------------------------------------------------------------------
  Scalar lowerOf(int c) const noexcept { return c < n_ ? lb_(c) : lbA_(c - n_); }
  Scalar upperOf(int c) const noexcept { return c < n_ ? ub_(c) : ubA_(c - n_); }
  bool isZeroRow(int c) const noexcept { return c >= n_ && row_scale_(c - n_) == 0; }
  // Right-hand side b of n'z >= b for the given side (+1 lower, -1 upper).
  Scalar rhsOf(int c, int sign) const noexcept { return sign > 0 ? lowerOf(c) : -upperOf(c); }
  Scalar valueOf(int c) const noexcept { return c < n_ ? z_(c) : Az_(c - n_); }
  Scalar rowDot(int c, const Vector& x) const noexcept {
    if (c < n_) return x(c);
    const int len = group_len_((c - n_) / 4);
    return rowOf(c - n_, len).dot(x.head(len).transpose());
  }
  static Scalar tolScale(Scalar b) noexcept {
    const Scalar a = std::abs(b);
    return a > 1 ? a : Scalar(1);
  }

  // x <- F^-1 x and x <- F^-T x for the factor F = P L of H + delta I (P reverses the order of
  // the variables, L L' = P (H + delta I) P; x: a full-length Vector).
  void solveL(Vector& x) const noexcept {
    x.reverseInPlace();
    detail::solveLowerInPlace(n_, L_.data(), int(L_.outerStride()), Ldinv_.data(), x.data());
  }
  void solveLt(Vector& x) const noexcept {
    detail::solveUpperInPlace(n_, Lt_.data(), int(Lt_.outerStride()), Ldinv_.data(), x.data());
    x.reverseInPlace();
  }

  // First entry of F^-1 n_c that can be nonzero: F^-1 e_j = L^-1 e_(n-1-j) starts at n - 1 - j,
  // and a row that is zero beyond column len starts at n - len.
  int normalStart(int c) const noexcept {
    return c < n_ ? n_ - 1 - c : n_ - group_len_((c - n_) / 4);
  }

  // x = P a_i (row i of A_ reversed; its zeros beyond group_len_ become leading zeros).
  template <typename V>
  void loadReversedRow(int i, V&& x) const noexcept {
    const int len = group_len_(i / 4);
    const Scalar* a = rowData() + static_cast<long>(i) * rowStride();
    x.head(n_ - len).setZero();
    for (int t = 0; t < len; ++t) x(n_ - 1 - t) = a[t];
  }

  // x.head(q_) <- R^-1 x.head(q_) with the working set's R (column-oriented, 1 / diag(R) kept
  // by appendConstraint and removeConstraint).
  template <typename V>
  void solveR(V& x) const noexcept {
    detail::solveUpperInPlace(q_, R_.data(), int(R_.outerStride()), Rdinv_.data(), x.data());
  }

  // v_ = F^-1 (sign n_c), zero above v_start_ = normalStart(c): only the trailing block of L
  // from there is used. F^-1 a_i of a row is cached until the next factorisation: in
  // hot-started sequences the same rows re-enter.
  void transformNormal(int c, int sign) noexcept {
    const int j = normalStart(c), i = c - n_;
    v_start_ = j;
    if (c >= n_ && row_cached_(i)) {
      v_ = row_cache_.col(i);
    } else {
      if (c < n_) {
        v_.setZero();
        v_(j) = Scalar(1);
      } else {
        loadReversedRow(i, v_);
      }
      const int ld = int(L_.outerStride());
      detail::solveLowerInPlace(n_ - j, L_.data() + static_cast<long>(j) * ld + j, ld,
                                Ldinv_.data() + j, v_.data() + j);
      if (c >= n_) {
        row_cache_.col(i) = v_;
        row_cached_(i) = 1;
      }
    }
    if (sign < 0) v_ = -v_;
  }

  // From v_ (zero above v_start_): d1_ = Q1'v, w_ = v - Q1 d1 (re-orthogonalised once when much
  // was removed). Q1 is zero above q_start_, so the products use only the rows below
  // max(v_start_, q_start_) and q_start_; w_ is zero above w_start_. Returns |w|^2; sets
  // v_norm2_.
  // When to re-orthogonalise: one classical Gram-Schmidt pass leaves w with a component along
  // Q1 of about eps |v| (times a modest factor in n), so w / |w| is orthogonal to Q1 to about
  // eps |v| / |w|; a second pass is taken when |w| < kReorthogonalise |v| ("twice is enough").
  // At 0.5, 90 % of the normals entering the quad's predictive QP take it (the FoV rows of
  // consecutive nodes are nearly parallel: |w|^2 / |v|^2 is 0.01-0.25 for 71 % of them, below
  // 0.01 for 21 %). Lower thresholds were tried in session 13: 0.3 would spare only a sixth of
  // the second passes, and at 0.2 or 0.1 the working-set points drifted past workingSetDrift()'s
  // tolerance, whose refinement rounds (up to three per QP on the quad with one pair) cost more
  // than the passes saved (1.02-1.04x the step).
  static constexpr double kReorthogonalise = 0.5;
  Scalar project() noexcept {
    v_norm2_ = v_.squaredNorm();
    w_start_ = std::min(v_start_, q_start_);
    if (q_ == 0) {
      w_ = v_;
      return v_norm2_;
    }
    const int lo = std::max(v_start_, q_start_), nq = n_ - q_start_;
    auto Q1 = Q_.block(q_start_, 0, nq, q_);
    d1_.head(q_).noalias() = Q_.block(lo, 0, n_ - lo, q_).transpose() * v_.segment(lo, n_ - lo);
    w_ = v_;
    w_.segment(q_start_, nq).noalias() -= Q1 * d1_.head(q_);
    Scalar wn2 = w_.squaredNorm();
    if (wn2 < Scalar(kReorthogonalise * kReorthogonalise) * v_norm2_) {
      tmp2_.head(q_).noalias() = Q1.transpose() * w_.segment(q_start_, nq);
      w_.segment(q_start_, nq).noalias() -= Q1 * tmp2_.head(q_);
      d1_.head(q_) += tmp2_.head(q_);
      wn2 = w_.squaredNorm();
    }
    return wn2;
  }

  bool dependent(Scalar wn2) const noexcept {
    const Scalar tol = Scalar(settings_.dependency_tol);
    return !(wn2 > tol * tol * v_norm2_) || v_norm2_ == 0;
  }

  // Append the constraint whose projection is in v_/d1_/w_ (|w|^2 = wn2) to the factorisation.
  void appendConstraint(int c, int sign, Scalar wn2, Scalar multiplier) noexcept {
    const Scalar wn = std::sqrt(wn2);
    Q_.col(q_) = w_ / wn;
    q_start_ = std::min(q_start_, w_start_);
    if (q_ > 0) R_.col(q_).head(q_) = d1_.head(q_);
    R_(q_, q_) = wn;
    Rdinv_(q_) = Scalar(1) / wn;
    active_(q_) = c;
    active_sign_(q_) = static_cast<signed char>(sign);
    u_(q_) = multiplier;
    ++q_;
  }

  // Remove working-set entry k; Givens rotations restore R, applied to Q1 as well.
  void removeConstraint(int k) noexcept {
    for (int j = k; j + 1 < q_; ++j) {
      R_.col(j).head(j + 2) = R_.col(j + 1).head(j + 2);
      active_(j) = active_(j + 1);
      active_sign_(j) = active_sign_(j + 1);
      u_(j) = u_(j + 1);
    }
    for (int j = k; j + 1 < q_; ++j) {
      // M = [c s; -s c] zeroes R(j+1, j); R <- M R, Q1 <- Q1 M'.
      const Scalar a0 = R_(j, j), b0 = R_(j + 1, j);
      const Scalar rr = std::sqrt(a0 * a0 + b0 * b0);  // R entries are O(1): no overflow
      const Scalar cs = rr > 0 ? a0 / rr : Scalar(1), sn = rr > 0 ? b0 / rr : Scalar(0);
      R_(j, j) = rr;
      R_(j + 1, j) = 0;
      const int rest = q_ - 1 - (j + 1);
      if (rest > 0) {
        auto top = R_.row(j).segment(j + 1, rest);
        auto bot = R_.row(j + 1).segment(j + 1, rest);
        for (int c = 0; c < rest; ++c) {
          const Scalar a = top(c), b = bot(c);
          top(c) = cs * a + sn * b;
          bot(c) = -sn * a + cs * b;
        }
      }
      tmp2_ = Q_.col(j);
      Q_.col(j) = cs * tmp2_ + sn * Q_.col(j + 1);
      Q_.col(j + 1) = cs * Q_.col(j + 1) - sn * tmp2_;
    }
    --q_;
    R_.col(q_).setZero();
    R_.row(q_).setZero();
    for (int j = k; j < q_; ++j) Rdinv_(j) = Scalar(1) / R_(j, j);
  }

  // ---- the primal-dual point of the working set ---------------------------------------------
  // Solves H_d z + hv = N u, N'z = b_W (H_d = H + delta I) with the factorisation:
  // z = F^-T (-(g - Q1 c1) + Q1 y), u = R^-1 (y + c1), g = F^-1 hv, c1 = Q1' g, R' y = b_W.
  // b_W is taken from the bounds (use_bounds) or from r_.
  void workingSetSolve(const Vector& hv, bool use_bounds, Vector& z_out, Vector& u_out) noexcept {
    s_ = hv;
    solveL(s_);  // g
    if (q_ > 0) {
      auto Q1 = Q_.leftCols(q_);
      d1_.head(q_).noalias() = Q1.transpose() * s_;  // c1
      if (use_bounds) {
        for (int k = 0; k < q_; ++k) r_(k) = rhsOf(active_(k), active_sign_(k));
      }
      R_.topLeftCorner(q_, q_).transpose().template triangularView<Eigen::Lower>().solveInPlace(
          r_.head(q_));  // y
      tmp2_.head(q_) = d1_.head(q_) + r_.head(q_);
      w_ = -s_;
      w_.noalias() += Q1 * tmp2_.head(q_);
      u_out.head(q_) = tmp2_.head(q_);
      solveR(u_out);
    } else {
      w_ = -s_;
    }
    z_out = w_;
    solveLt(z_out);
  }

  // The working-set point, plus one step of iterative refinement when H was regularised (the
  // solve then amplifies round-off by about 1/delta).
  // with_az = false leaves A z stale (az_stale_) for callers that only need z and u.
  void computePoint(bool with_az = true) noexcept {
    workingSetSolve(h_eff_, true, z_, u_);
    z_pre_ = w_;
    az_stale_ = true;
    if (delta_ > 0) {
      updateAz();
      // Residuals of H_d z + h_eff = N u and N'z = b_W.
      res_.noalias() = H_ * z_;
      res_ += delta_ * z_ + h_eff_;
      for (int k = 0; k < q_; ++k) {
        const int c = active_(k);
        const Scalar y = Scalar(active_sign_(k)) * u_(k);
        if (c < n_) {
          res_(c) -= y;
        } else {
          res_.noalias() -= y * rowOf(c - n_, n_).transpose();
        }
        r_(k) = rhsOf(c, active_sign_(k)) - Scalar(active_sign_(k)) * valueOf(c);
      }
      workingSetSolve(res_, false, dz_, du_);
      z_ += dz_;
      z_pre_ += w_;
      if (q_ > 0) u_.head(q_) += du_.head(q_);
      az_stale_ = true;
    }
    if (with_az) updateAz();
  }

  // The row-prefix products pay when the rows' prefixes (their groups' lengths, `area` entries
  // in all) cover at most 80 % of A.
  void setPrefixRows(long area) noexcept { prefix_rows_ = 5 * area <= 4L * long(m_) * long(n_); }

  void updateAz() noexcept {
    if (m_ > 0) {
      if (prefix_rows_) {
        detail::rowPrefixProduct(m_, rowData(), rowStride(), group_len_.data(), z_.data(),
                                 Az_.data());
      } else {
        using RowMap =
            Eigen::Map<const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>,
                       0, Eigen::OuterStride<>>;
        Az_.noalias() = RowMap(rowData(), m_, n_, Eigen::OuterStride<>(rowStride())) * z_;
      }
    }
    az_stale_ = false;
  }
  void ensureAz() noexcept {
    if (az_stale_) updateAz();
  }

  // ---- working set bookkeeping ----------------------------------------------------------------
  // Make ws_ consistent with the current bounds. Returns true when nothing had to change and the
  // factorised set equals ws_ (the hot-start QR can be reused).
  bool sanitiseWorkingSet() noexcept;

  // Rebuild the QR factor for ws_: equalities first, then the stored inequalities; a dependent
  // entry is dropped from the set (an inconsistent dependent equality is found later as a
  // violated constraint, with its certificate). Within each pass the normals with the fewest
  // nonzeros in F^-1 space come first (normalStart descending): then every column of Q1 so far
  // is zero above the latest one's start and project() works on the trailing rows only.
  void rebuild() noexcept {
    q_ = 0;
    q_start_ = n_;
    // F^-1 a_i of every row of the working set not cached yet, in one blocked pass.
    int count = 0;
    for (int i = 0; i < m_; ++i) {
      if (ws_(n_ + i) == kInactive || row_cached_(i)) continue;
      loadReversedRow(i, row_cache_.col(i));
      row_cached_(i) = 1;
      batch_first_(count) = normalStart(n_ + i);
      batch_(count++) = i;
    }
    if (count > 0) {
      detail::solveLowerInPlaceColumns(n_, L_.data(), int(L_.outerStride()), Ldinv_.data(),
                                       row_cache_.data(), int(row_cache_.outerStride()),
                                       batch_.data(), count, batch_first_.data());
    }
    int total = 0;
    for (int c = 0; c < n_ + m_; ++c)
      if (ws_(c) != kInactive) order_(total++) = c;
    std::sort(order_.data(), order_.data() + total, [this](int a, int b) {
      const int sa = normalStart(a), sb = normalStart(b);
      return sa != sb ? sa > sb : a < b;
    });
    for (int pass = 0; pass < 2; ++pass) {
      int block[kRebuildBlock], signs[kRebuildBlock], b = 0;
      for (int e = 0; e < total; ++e) {
        const int c = order_(e);
        const int code = ws_(c);
        if (code == kInactive || (pass == 0) != (code == kEquality)) continue;
        const int sign = code == kUpper ? -1 : 1;
        if constexpr (kBlockRebuild) {
          block[b] = c;
          signs[b] = sign;
          if (++b == kRebuildBlock) {
            rebuildBlock(block, signs, b);
            b = 0;
          }
          continue;
        }
        if (q_ >= n_) {
          ws_(c) = code == kEquality ? kEquality : kInactive;
          continue;
        }
        transformNormal(c, sign);
        const Scalar wn2 = project();
        if (dependent(wn2)) {
          if (code != kEquality) ws_(c) = kInactive;
          continue;
        }
        appendConstraint(c, sign, wn2, Scalar(0));
      }
      if constexpr (kBlockRebuild)
        if (b > 0) rebuildBlock(block, signs, b);
    }
    qr_valid_ = true;
  }

  // rebuild()'s Gram-Schmidt on b <= kRebuildBlock normals of the working set at once (double,
  // AVX-512), in their order: their projections against the columns Q1 had before them are two
  // classical passes as GEMMs on the block (the normals as the rows of Vt_, b x n), each reading
  // Q1 once for the b normals instead of once per normal and pass. Then, one normal at a time,
  // the projection against the columns appended from the same block (a second pass when |w|
  // halved, as in project()), the dependency test and the append, as one project() would do.
  // The same factorisation up to round-off; the second pass against the earlier columns is taken
  // for the whole block when one of its normals needs it.
  // Called only under `if constexpr (kBlockRebuild)`; written for any packet size, as an explicit
  // instantiation (pnmpc_qp_prebuilt, a consumer without -march) compiles it whatever the packet.
  void rebuildBlock(const int* cs, const int* signs, int b) noexcept {
    constexpr int kB = kRebuildBlock;
    const int q0 = q_, ldq = int(Q_.outerStride());
    int block_start[kB];     // the normals' normalStart()
    Scalar block_norm2[kB];  // their |v|^2
    int vmin = n_;
    for (int j = 0; j < kB; ++j) {
      if (j < b) {
        transformNormal(cs[j], signs[j]);
        block_start[j] = v_start_;
        block_norm2[j] = v_.squaredNorm();
        vmin = std::min(vmin, v_start_);
        for (int i = 0; i < n_; ++i) Vt_(j, i) = v_(i);
      } else {
        for (int i = 0; i < n_; ++i) Vt_(j, i) = Scalar(0);
      }
    }
    const int qs = q_start_, nq = n_ - qs;
    bool second = false;  // the second pass against Q1, when one of the b normals needs it
    if (q0 > 0) {
      // Dt = V' Q1 over the rows where both can be nonzero; V' -= Dt Q1'; then once more when
      // one of them lost more than half its norm (as in project()).
      const int lo = std::max(vmin, qs);
      pnmpc::detail::gemmNN(kB, q0, n_ - lo, Vt_.data() + long(lo) * kB, kB, Q_.data() + lo, ldq,
                            Dt_.data(), kB, false);
      pnmpc::detail::gemmNTSub(kB, nq, q0, Dt_.data(), kB, Q_.data() + qs, ldq,
                               Vt_.data() + long(qs) * kB, kB);
      // |w_j|^2 of all rows at once: entry i of the kB rows is one packet (or two) of Vt_,
      // with two accumulators for the even and the odd i (each chain half as long).
      using namespace Eigen::internal;
      using Pk = pnmpc::detail::kernel::Packet;
      constexpr int kS = pnmpc::detail::kernel::kP, kNp = kB / kS;
      static_assert(kB % kS == 0, "a block of normals is whole packets");
      Pk even[kNp], odd[kNp];
      for (int p = 0; p < kNp; ++p) even[p] = odd[p] = pset1<Pk>(0.0);
      int i = std::min(qs, vmin);
      for (; i + 2 <= n_; i += 2)
        for (int p = 0; p < kNp; ++p) {
          const Pk x = ploadu<Pk>(Vt_.data() + long(i) * kB + p * kS);
          const Pk y = ploadu<Pk>(Vt_.data() + long(i + 1) * kB + p * kS);
          even[p] = pmadd(x, x, even[p]);
          odd[p] = pmadd(y, y, odd[p]);
        }
      if (i < n_)
        for (int p = 0; p < kNp; ++p) {
          const Pk x = ploadu<Pk>(Vt_.data() + long(i) * kB + p * kS);
          even[p] = pmadd(x, x, even[p]);
        }
      double wn2[kB];
      for (int p = 0; p < kNp; ++p) pstoreu(wn2 + p * kS, padd(even[p], odd[p]));
      for (int j = 0; j < b; ++j)
        second = second || wn2[j] < Scalar(kReorthogonalise * kReorthogonalise) * block_norm2[j];
      if (second) {
        pnmpc::detail::gemmNN(kB, q0, nq, Vt_.data() + long(qs) * kB, kB, Q_.data() + qs, ldq,
                              D2t_.data(), kB, false);
        pnmpc::detail::gemmNTSub(kB, nq, q0, D2t_.data(), kB, Q_.data() + qs, ldq,
                                 Vt_.data() + long(qs) * kB, kB);
      }
    }
    for (int j = 0; j < b; ++j) {
      const int c = cs[j];
      const int code = ws_(c);
      if (q_ >= n_) {
        ws_(c) = code == kEquality ? kEquality : kInactive;
        continue;
      }
      for (int i = 0; i < n_; ++i) w_(i) = Vt_(j, i);
      for (int k = 0; k < q0; ++k) d1_(k) = second ? Dt_(j, k) + D2t_(j, k) : Dt_(j, k);
      v_norm2_ = block_norm2[j];
      w_start_ = std::min(block_start[j], q_start_);
      Scalar wn2 = w_.squaredNorm();
      const int nb = q_ - q0;
      if (nb > 0) {
        const int rs = q_start_, nr = n_ - rs;
        auto Qb = Q_.block(rs, q0, nr, nb);
        d1_.segment(q0, nb).noalias() = Qb.transpose() * w_.segment(rs, nr);
        w_.segment(rs, nr).noalias() -= Qb * d1_.segment(q0, nb);
        const Scalar before = wn2;
        wn2 = w_.squaredNorm();
        if (wn2 < Scalar(kReorthogonalise * kReorthogonalise) * before) {
          tmp2_.head(nb).noalias() = Qb.transpose() * w_.segment(rs, nr);
          w_.segment(rs, nr).noalias() -= Qb * tmp2_.head(nb);
          d1_.segment(q0, nb) += tmp2_.head(nb);
          wn2 = w_.squaredNorm();
        }
      }
      if (dependent(wn2)) {
        if (code != kEquality) ws_(c) = kInactive;
        continue;
      }
      appendConstraint(c, signs[j], wn2, Scalar(0));
    }
  }

  void syncWorkingSetCodes() noexcept {
    for (int c = 0; c < n_ + m_; ++c) {
      if (ws_(c) != kEquality) ws_(c) = kInactive;
    }
    for (int k = 0; k < q_; ++k) {
      const int c = active_(k);
      if (ws_(c) != kEquality) ws_(c) = active_sign_(k) > 0 ? kLower : kUpper;
    }
  }

  bool isEqualityEntry(int k) const noexcept {
    const int c = active_(k);
    return lowerOf(c) == upperOf(c);
  }

  // Drop inequalities with negative multipliers (most negative first) until the working-set
  // point is dual feasible: the start point of the dual method. The drops count against
  // max_iterations; when the cap comes first, dual_feasible_ is false and iterate() stops
  // with IterationLimit (a warm start from a poor working set must not exceed the cap).
  void dropNegativeMultipliers() noexcept {
    // All negative multipliers are dropped together (from the back, so indices stay valid),
    // then the point is recomputed; repeated until none is left. Each round costs O(n^2).
    dual_feasible_ = true;
    for (;;) {
      int dropped = 0;
      for (int k = q_ - 1; k >= 0; --k) {
        if (u_(k) < 0 && !isEqualityEntry(k)) {
          if (info_.iterations >= settings_.max_iterations) {
            dual_feasible_ = false;
            break;
          }
          dropEntry(k);
          ++dropped;
          ++info_.iterations;
        }
      }
      if (dropped > 0) computePoint(/*with_az=*/false);
      if (dropped == 0 || !dual_feasible_) {
        ensureAz();
        return;
      }
    }
  }

  // ---- the dual active-set iterations -------------------------------------------------------
  bool outOfBudget() noexcept {
    if (info_.iterations >= settings_.max_iterations) return true;
    if (settings_.time_budget_us > 0 && (info_.iterations & 3) == 0) {
      const double us = std::chrono::duration<double, std::micro>(Clock::now() - start_).count();
      if (us > settings_.time_budget_us) return true;
    }
    return false;
  }

  // Most violated inactive constraint (relative violation); returns false if none.
  EIGEN_DONT_INLINE bool mostViolated(int* c_out, int* sign_out, Scalar* viol_out) const noexcept {
    // Vectorised exit for the usual last call of a solve: no value beyond its threshold, in the
    // working set or not. (A NaN in z is caught by the certificate in finish().)
    Scalar beyond =
        std::max((lo_thr_.head(n_) - z_).maxCoeff(), (z_ - hi_thr_.head(n_)).maxCoeff());
    if (m_ > 0) {
      beyond = std::max(
          {beyond, (lo_thr_.tail(m_) - Az_).maxCoeff(), (Az_ - hi_thr_.tail(m_)).maxCoeff()});
    }
    if (!(beyond > 0)) return false;
    Scalar best = 0;
    int best_c = -1, best_sign = 0;
    auto consider = [&](int c, Scalar val, Scalar lo, Scalar hi) {
      if (val < lo_thr_(c)) {
        const Scalar rel = (lo - val) / tolScale(lo);
        if (rel > best) {
          best = rel;
          best_c = c;
          best_sign = 1;
        }
      } else if (val > hi_thr_(c)) {
        const Scalar rel = (val - hi) / tolScale(hi);
        if (rel > best) {
          best = rel;
          best_c = c;
          best_sign = -1;
        }
      }
    };
    // Only the packets with a value beyond a threshold (a few: violated entries, and working-set
    // entries off their bounds by round-off) are looked at entry by entry.
    scanBeyond(0, n_, z_.data(), [&](int j) {
      if (in_set_(j) == 0) consider(j, z_(j), lb_(j), ub_(j));
    });
    scanBeyond(n_, m_, Az_.data(), [&](int i) {  // zero rows: Az = 0 against unscaled bounds
      if (in_set_(n_ + i) == 0) consider(n_ + i, Az_(i), lbA_(i), ubA_(i));
    });
    if (best_c < 0) return false;
    *c_out = best_c;
    *sign_out = best_sign;
    *viol_out = rhsOf(best_c, best_sign) - best_sign * valueOf(best_c);
    return true;
  }

  // visit(k) for each k < count with v[k] beyond its thresholds lo_thr_, hi_thr_ (entries
  // first + k), found two packets at a time.
  template <typename Visit>
  void scanBeyond(int first, int count, const Scalar* v, Visit&& visit) const noexcept {
    const Scalar *lo = lo_thr_.data() + first, *hi = hi_thr_.data() + first;
    int k = 0;
    if constexpr (std::is_same_v<Scalar, double>) {
      using namespace Eigen::internal;
      using Pk = pnmpc::detail::kernel::Packet;
      constexpr int kP = pnmpc::detail::kernel::kP;
      const Pk one = pset1<Pk>(1.0);
      for (; k + 2 * kP <= count; k += 2 * kP) {
        const Pk x0 = ploadu<Pk>(v + k), x1 = ploadu<Pk>(v + k + kP);
        const Pk out =
            por(por(pcmp_lt(x0, ploadu<Pk>(lo + k)), pcmp_lt(ploadu<Pk>(hi + k), x0)),
                por(pcmp_lt(x1, ploadu<Pk>(lo + k + kP)), pcmp_lt(ploadu<Pk>(hi + k + kP), x1)));
        if (predux_max(pand(out, one)) > 0) {
          for (int t = k; t < k + 2 * kP; ++t)
            if (v[t] < lo[t] || v[t] > hi[t]) visit(t);
        }
      }
    }
    for (; k < count; ++k)
      if (v[k] < lo[k] || v[k] > hi[k]) visit(k);
  }

  // Checks the infeasibility certificate n_p = N r (r_k <= 0 on inequalities), b_p > r'b_W:
  // 1 = proven infeasible, 0 = p is implied by the working set (gap within tolerance),
  // -1 = the combination does not reproduce n_p (numerical breakdown).
  int certifyInfeasible(int p, int sign) noexcept {
    if (isZeroRow(p)) return 1;  // 0 >= b_p > 0 (or 0 <= b_p < 0)
    tmp_.setZero();
    if (p < n_) {
      tmp_(p) = Scalar(sign);
    } else {
      tmp_ = Scalar(sign) * rowOf(p - n_, n_).transpose();
    }
    Scalar combo_rhs = 0, scale = 1;
    for (int k = 0; k < q_; ++k) {
      const int c = active_(k);
      const Scalar coef = r_(k) * Scalar(active_sign_(k));
      if (c < n_) {
        tmp_(c) -= coef;
      } else {
        tmp_.noalias() -= coef * rowOf(c - n_, n_).transpose();
      }
      combo_rhs += r_(k) * rhsOf(c, active_sign_(k));
      scale = std::max(scale, std::abs(r_(k)));
    }
    const Scalar bp = rhsOf(p, sign);
    const Scalar resid = tmp_.template lpNorm<Eigen::Infinity>();
    const Scalar gap = bp - combo_rhs;
    if (!(resid <= Scalar(1e-8) * scale)) return -1;
    return gap > Scalar(settings_.feasibility_tol) * tolScale(bp) ? 1 : 0;
  }

  // Goldfarb-Idnani main loop from the current (dual feasible) working-set point.
  QpStatus iterate() noexcept {
    for (;;) {
      if (!dual_feasible_) return QpStatus::IterationLimit;
      int p = -1, sign = 0;
      Scalar viol = 0;
      ensureAz();
      if (!mostViolated(&p, &sign, &viol)) return QpStatus::Optimal;
      if (isZeroRow(p)) return QpStatus::Infeasible;
      Scalar up = 0;  // multiplier of the entering constraint
      for (;;) {
        if (outOfBudget()) return QpStatus::IterationLimit;
        transformNormal(p, sign);
        const Scalar wn2 = project();
        const bool dep = dependent(wn2);
        if (q_ > 0) {
          r_.head(q_) = d1_.head(q_);
          solveR(r_);
        }
        // Dual ratio test over the inequalities of the working set.
        Scalar rmax = 0;
        for (int k = 0; k < q_; ++k) rmax = std::max(rmax, std::abs(r_(k)));
        const Scalar rtol = Scalar(1e-13) * std::max(Scalar(1), rmax);
        Scalar t1 = kInf;
        int kb = -1;
        for (int k = 0; k < q_; ++k) {
          if (r_(k) <= rtol || isEqualityEntry(k)) continue;
          const Scalar ratio = std::max(Scalar(0), u_(k)) / r_(k);
          if (ratio < t1 || (ratio == t1 && kb >= 0 && r_(k) > r_(kb))) {
            t1 = ratio;
            kb = k;
          }
        }
        const Scalar t2 = dep ? kInf : viol / wn2;
        if (kb < 0 && dep) {
          // n_p is a combination of the working set with no blocking multiplier: either a proof
          // of infeasibility, or p is implied by the working set and only looks violated
          // through round-off drift; then re-solve the working set exactly and skip p until
          // the working set loses a constraint.
          const int cert = certifyInfeasible(p, sign);
          if (cert > 0) return QpStatus::Infeasible;
          if (cert < 0) return QpStatus::NumericalFailure;
          in_set_(p) = kSkipped;
          ++skipped_;
          computePoint();
          dropNegativeMultipliers();
          break;
        }
        ++info_.iterations;
        if (dep) {  // no primal progress possible: pure dual step, drop the blocking entry
          if (q_ > 0) u_.head(q_) -= t1 * r_.head(q_);
          up += t1;
          dropEntry(kb);
          continue;
        }
        const Scalar t = std::min(t1, t2);
        s_ = w_;
        solveLt(s_);  // s = F^-T w
        z_ += t * s_;
        z_pre_ += t * w_;
        if (q_ > 0) u_.head(q_) -= t * r_.head(q_);
        up += t;
        if (t2 <= t1) {
          appendConstraint(p, sign, wn2, up);
          markEntered(p, sign);
          updateAz();
          break;
        }
        dropEntry(kb);
        az_stale_ = true;  // only p's value is needed until p enters
        viol = rhsOf(p, sign) - Scalar(sign) * rowDot(p, z_);
        if (!(viol > 0)) {  // satisfied by the partial step (round-off): add it if possible
          if (up > 0) {
            transformNormal(p, sign);
            const Scalar wn2b = project();
            if (!dependent(wn2b)) {
              appendConstraint(p, sign, wn2b, up);
              markEntered(p, sign);
            }
          }
          break;
        }
      }
    }
  }

  void dropEntry(int k) noexcept {
    const int c = active_(k);
    if (ws_(c) != kEquality) ws_(c) = kInactive;
    in_set_(c) = 0;
    removeConstraint(k);
    if (skipped_ > 0) clearSkipped();
  }
  void clearSkipped() noexcept {
    for (int i = 0; i < n_ + m_; ++i) {
      if (in_set_(i) == kSkipped) in_set_(i) = 0;
    }
    skipped_ = 0;
  }
  void markEntered(int c, int sign) noexcept {
    if (ws_(c) != kEquality) ws_(c) = sign > 0 ? kLower : kUpper;
    in_set_(c) = 1;
  }

  // One full solve from ws_ (rebuilt unless reuse_factor), with proximal rounds for PSD H.
  QpStatus run(bool reuse_factor) noexcept;

  // True when an entry of the working set is off its bound by more than the tolerance.
  bool workingSetDrift() const noexcept {
    const Scalar tol = Scalar(settings_.feasibility_tol) * Scalar(1e-2);
    for (int k = 0; k < q_; ++k) {
      const int c = active_(k);
      const Scalar b = rhsOf(c, active_sign_(k));
      if (std::abs(Scalar(active_sign_(k)) * valueOf(c) - b) > tol * tolScale(b)) return true;
    }
    return false;
  }

  void refreshInSet() noexcept {
    in_set_.setZero(n_ + m_);
    skipped_ = 0;
    for (int k = 0; k < q_; ++k) in_set_(active_(k)) = 1;
  }

  // ---- outputs ----------------------------------------------------------------------------
  void resetInfo() noexcept {
    info_ = QpInfo{};
    info_.regularisation = double(delta_);
  }

  QpStatus finish(QpStatus st, Clock::time_point t0) noexcept;
  // A warm or hot start that ended in NumericalFailure, solved again from the empty working set
  // (settings_.retry_cold): a stale working set can lead the iterations to a point the
  // certificate rejects where a cold start does not (the softened QP of an infeasible-FoV start,
  // session 5: primal and complementarity residuals 7e-6 warm, 3e-11 cold).
  QpStatus retryCold(QpStatus st, Clock::time_point t0) noexcept;

  // Duals (unscaled), objective and scaled KKT residuals of the current point.
  void computeOutputs() noexcept {
    yb_.setZero();
    yc_.setZero();
    tmp_.setZero();  // yb in scaled terms is yb itself; tmp_ accumulates A_s' yc_s
    Scalar dual_inf = 0, comp = 0, umax = 1;
    for (int k = 0; k < q_; ++k) {
      const int c = active_(k);
      const Scalar y = Scalar(active_sign_(k)) * u_(k);
      if (!isEqualityEntry(k)) dual_inf = std::max(dual_inf, -u_(k));
      const Scalar slack = Scalar(active_sign_(k)) * valueOf(c) - rhsOf(c, active_sign_(k));
      comp = std::max(comp, std::abs(u_(k) * slack) / tolScale(rhsOf(c, active_sign_(k))));
      umax = std::max(umax, std::abs(u_(k)));
      if (c < n_) {
        yb_(c) += y;
      } else {
        yc_(c - n_) += y;
        // tmp_ += y a_c over the row's group length: a plain loop, which vectorises without
        // the set-up of a dynamic-size Eigen expression per entry
        const int len = group_len_((c - n_) / 4);
        const Scalar* a = rowData() + static_cast<long>(c - n_) * rowStride();
        Scalar* t = tmp_.data();
        for (int j = 0; j < len; ++j) t[j] += y * a[j];
      }
    }
    // H z through the factor, which reads half the bytes of H: z = P L^-T z_pre_, so
    // H z = P L L' P z = P L z_pre_ (- delta z when H was regularised). It differs from the
    // product with H by the backward errors of the Cholesky factor and of the L^-T solves,
    // both below (n + 1) eps |L| |L'| |z| <= (n + 1) eps n max(H_jj) |z|_inf (~7e-13 relative
    // for n = 80), six orders below optimality_tol; QpRandom.StationarityThroughTheFactor...
    // checks it against H.
    detail::lowerProduct(n_, L_.data(), int(L_.outerStride()), z_pre_.data(), res_.data());
    tmp2_ = res_.reverse();
    if (delta_ > 0) tmp2_ -= delta_ * z_;
    const Scalar obj = Scalar(0.5) * z_.dot(tmp2_) + h_.dot(z_);
    const Scalar ref = std::max(
        {Scalar(1), tmp2_.template lpNorm<Eigen::Infinity>(), h_.template lpNorm<Eigen::Infinity>(),
         yb_.template lpNorm<Eigen::Infinity>(), tmp_.template lpNorm<Eigen::Infinity>()});
    tmp2_ += h_;
    tmp2_ -= yb_;
    tmp2_ -= tmp_;
    // Relative violations (lo - val) / max(1, |lo|); an infinite bound has a zero inverse scale
    // and lo - val = -inf, clipped to 0 (a non-finite z fails the finiteness check in finish()).
    Scalar primal = 0;
    if (n_ > 0) {
      primal = std::max(
          {primal,
           ((lb_ - z_).array().max(Scalar(0)) / lb_.array().abs().max(Scalar(1))).maxCoeff(),
           ((z_ - ub_).array().max(Scalar(0)) / ub_.array().abs().max(Scalar(1))).maxCoeff()});
    }
    if (m_ > 0) {
      // A row value is known only to its rounding error, at most (n + 2) eps |a_i|_2 |z|_2 <=
      // (n + 2) eps sqrt(n) |z|_inf for the unit rows of A_ (n for the product, 2 for the
      // scaling), and a violation is certified only up to it. Without it a point of 1e151 whose
      // row values cancel to 0 read as feasible (fuzz finding 7). For |z| ~ 10 and n = 80 it is
      // ~1e-12: added to the largest violation (an upper bound of the per-row form); only where
      // it matters is it added row by row (nonzero rows; the error is relative to the bound).
      const Scalar err = Scalar(n_ + 2) * Eigen::NumTraits<Scalar>::epsilon() *
                         std::sqrt(Scalar(n_)) * (n_ > 0 ? z_.cwiseAbs().maxCoeff() : Scalar(0));
      if (!(err > Scalar(1e-9)) || zero_rows_ == m_) {  // NaN: the finiteness check fails
        primal = std::max(
            {primal,
             ((lbA_ - Az_).array().max(Scalar(0)) / lbA_.array().abs().max(Scalar(1))).maxCoeff(),
             ((Az_ - ubA_).array().max(Scalar(0)) / ubA_.array().abs().max(Scalar(1))).maxCoeff()});
        if (zero_rows_ < m_) primal += err;
      } else {
        const auto row_err = err * (row_scale_.array() != Scalar(0)).template cast<Scalar>();
        const auto below = ((lbA_ - Az_).array() + row_err).max(Scalar(0));
        const auto above = ((Az_ - ubA_).array() + row_err).max(Scalar(0));
        primal = std::max({primal, (below / lbA_.array().abs().max(Scalar(1))).maxCoeff(),
                           (above / ubA_.array().abs().max(Scalar(1))).maxCoeff()});
      }
    }
    for (int k = 0; k < q_; ++k) {  // unscale: A' yc = A_s' yc_s
      const int c = active_(k);
      if (c >= n_) yc_(c - n_) *= row_scale_(c - n_);
    }
    info_.stationarity = double(tmp2_.template lpNorm<Eigen::Infinity>() / ref);
    info_.primal_feasibility = double(primal);
    info_.dual_feasibility = double(dual_inf);
    info_.complementarity = double(comp / umax);
    info_.objective = double(obj);
    info_.working_set_size = q_;
  }

  // ---- members ------------------------------------------------------------------------------
  int n_, m_;
  QpSettings settings_;
  bool sizes_ok_ = true;
  bool has_factor_ = false;  // L_, A_, row_scale_ and row_cache_ belong to the last solve()
  bool has_ws_ = false;      // ws_ holds a working set to warm start from
  bool qr_valid_ = false;    // Q_, R_, active_ factorise the working set in ws_
  int q_ = 0;
  int skipped_ = 0;            // constraints marked kSkipped in in_set_
  bool az_stale_ = true;       // Az_ does not belong to z_
  bool dual_feasible_ = true;  // false: dropNegativeMultipliers stopped at the iteration cap
  int zero_rows_ = 0;
  Scalar row_lo_max_ = 0, row_hi_min_ = 0;  // max(lbA_), min(ubA_) (scaled), prepareBounds()
  bool tight_ = false;  // some ub - lb or (scaled) ubA_ - lbA_ is not > 0: an equality, maybe
  Scalar delta_ = 0;
  Clock::time_point start_{};
  QpInfo info_;

  SquareMatrix H_, Q_, R_;
  SquareMatrix L_;         // P (H + delta I) P = L L' in the lower triangle (upper: stale)
  SquareMatrix Lt_;        // L' in the upper triangle, for the L^-T solves
  Vector Ldinv_;           // 1 / diag(L): the triangular solves multiply instead of divide
  Vector Rdinv_;           // 1 / diag(R) of the working set's QR
  RowMatrix A_;            // rows scaled to unit norm (zero rows stay zero)
  CacheMatrix row_cache_;  // column i: F^-1 a_i when row_cached_(i)
  Eigen::Matrix<int, NC, 1> row_cached_;
  Eigen::Matrix<int, NC, 1> batch_;        // rows transformed together in rebuild()
  Eigen::Matrix<int, NC, 1> batch_first_;  // their normalStart()
  WorkingSet order_;                       // rebuild()'s order of the working set
  int v_start_ = 0, w_start_ = 0;          // v_, w_ are zero above these entries
  BlockMatrix Vt_, Dt_, D2t_;              // rebuildBlock(): normals, Q1 coefficients (rows)
  int q_start_ = 0;                        // the columns of Q1 are zero above this entry
  Eigen::Matrix<int, NC, 1> copy_len_;     // rows 4g .. 4g + 3 of the copy A_ are zero from here
  const Scalar* a_ref_ = nullptr;          // the caller's rows when referenced (rowData())
  const int* declared_len_ = nullptr;      // declareRows() for the next solve()
  long a_ref_ld_ = 0;
  Eigen::Matrix<int, NC, 1> group_len_;  // rows 4g .. 4g + 3 of A_ are zero from this column
                                         // on (entries g <= (m - 1) / 4; see findRowLengths)
  bool prefix_rows_ = false;             // A_ z over the row prefixes (rowPrefixProduct)
  RowVector row_scale_, lbA_, ubA_, Az_, yc_;
  RowVector bound_scale_;  // row_scale_ with 1 for zero rows: the factor of the row bounds
  ConstraintVector lo_thr_, hi_thr_;  // see prepareBounds()
  Vector h_, h_eff_, lb_, ub_, z_, z_prev_, yb_, v_, w_, s_, d1_, r_, u_, tmp_, tmp2_;
  // z = P L^-T z_pre_, kept with z_: H z = P L z_pre_ (computeOutputs)
  Vector z_pre_;
  Vector res_, dz_, du_;  // iterative refinement
  Scalar v_norm2_ = 0;
  IntVector active_;
  SignVector active_sign_;
  WorkingSet ws_, in_set_;
};

// ---- out-of-class members: the solver proper. Defined outside the class so that they are not
// implicitly inline: an `extern template` declaration (PNMPC_PREBUILT_QP, below) then keeps
// every translation unit that includes this header from instantiating them again.

template <int NV, int NC, typename Scalar>
QpStatus ActiveSetQp<NV, NC, Scalar>::factorise() noexcept {
  Scalar max_diag = 0;
  for (int j = 0; j < n_; ++j) max_diag = std::max(max_diag, std::abs(H_(j, j)));
  const Scalar scale = std::max(Scalar(1), max_diag);
  delta_ = 0;
  L_ = H_.reverse();  // P H P (see solveL)
  bool ok = detail::choleskyLower(n_, L_.data(), int(L_.outerStride()));
  if (ok) {
    // Treat near-singular pivots as singular: pivot^2 below 1e-10 * scale.
    for (int j = 0; j < n_; ++j) {
      if (!(L_(j, j) * L_(j, j) > Scalar(1e-10) * scale)) ok = false;
    }
  }
  if (!ok) {
    delta_ = Scalar(settings_.psd_regularisation) * scale;
    if (!(delta_ > 0)) return QpStatus::NumericalFailure;
    L_ = H_.reverse();
    L_.diagonal().array() += delta_;
    if (!detail::choleskyLower(n_, L_.data(), int(L_.outerStride())))
      return QpStatus::NumericalFailure;
  }
  Lt_.template triangularView<Eigen::Upper>() = L_.transpose();
  Ldinv_ = L_.diagonal().cwiseInverse();
  info_.regularisation = double(delta_);
  qr_valid_ = false;
  row_cached_.setZero();
  return QpStatus::Optimal;
}

template <int NV, int NC, typename Scalar>
bool ActiveSetQp<NV, NC, Scalar>::sanitiseWorkingSet() noexcept {
  bool unchanged = true;
  auto fix = [&](int c, Scalar lo, Scalar hi, bool zero_row) {
    int code = ws_(c);
    if (zero_row) {
      code = kInactive;
    } else if (lo == hi) {
      code = kEquality;
    } else if (code == kEquality || (code == kLower && lo == -kInf) ||
               (code == kUpper && hi == kInf)) {
      code = kInactive;
    }
    if (code != ws_(c)) {
      unchanged = false;
      ws_(c) = code;
    }
  };
  auto visit = [&](int c) {
    if (c < n_) {
      fix(c, lb_(c), ub_(c), false);
    } else {
      fix(c, lbA_(c - n_), ubA_(c - n_), row_scale_(c - n_) == 0);
    }
  };
  // Most entries are inactive and stay so: only lo = hi changes them (a zero row changes only an
  // active code). Entries are screened eight at a time by a branch-free flag mask; without
  // equalities only the working set's own codes are screened (the gaps are prepareBounds', the
  // rows' after the scaling, which may round two close bounds to one value). With a branch
  // per entry, mispredicted at every scattered working-set entry, this took 7.0 % of the ts2ms hot
  // solves' time (perf, Zen 2); screened, 3.6 %.
  auto screen = [&](int first, int count, auto&& flagged) {
    int j = 0;
    for (; j + 8 <= count; j += 8) {
      unsigned mask = 0;
      for (int k = 0; k < 8; ++k) mask |= unsigned(flagged(first + j + k)) << k;
      while (mask != 0) {
        visit(first + j + detail::lowestSetBit(mask));
        mask &= mask - 1;
      }
    }
    for (; j < count; ++j)
      if (flagged(first + j)) visit(first + j);
  };
  const bool plain = !tight_;
  if (plain) {
    // Only the working set's entries: eight codes at a time, skipped when all are inactive
    // (kInactive is 0; an OR of the eight, which vectorises, where the flag mask took a compare
    // and a shift per entry).
    const int* ws = ws_.data();
    const int total = n_ + m_;
    int j = 0;
    for (; j + 8 <= total; j += 8) {
      int any = 0;
      for (int k = 0; k < 8; ++k) any |= ws[j + k];
      if (any == 0) continue;
      for (int k = 0; k < 8; ++k)
        if (ws[j + k] != kInactive) visit(j + k);
    }
    for (; j < total; ++j)
      if (ws[j] != kInactive) visit(j);
  } else {
    screen(0, n_, [&](int c) { return (int(ws_(c) != kInactive) | int(lb_(c) == ub_(c))) != 0; });
    screen(n_, m_, [&](int c) {
      const int i = c - n_;
      return (int(ws_(c) != kInactive) | int(lbA_(i) == ubA_(i))) != 0;
    });
  }
  return unchanged;
}

template <int NV, int NC, typename Scalar>
QpStatus ActiveSetQp<NV, NC, Scalar>::run(bool reuse_factor) noexcept {
  // Zero rows are checked directly: 0 in [lbA, ubA] or a one-line certificate. So are rows
  // whose finite bound overflowed in the scaling to unit norm (|bound| / |a| above the largest
  // double): a lower bound of +inf or an upper one of -inf holds for no finite z. (One that
  // became -inf or +inf on its relaxed side holds for every representable z and stays free.)
  // (A zero row keeps its bounds unscaled, which loadVectors checked: never +inf / -inf. The
  // extremes are prepareBounds', whose bounds hold no NaN.)
  if (m_ > 0 && (row_lo_max_ == kInf || row_hi_min_ == -kInf)) {
    z_.setZero();
    z_pre_.setZero();
    return QpStatus::Infeasible;
  }
  for (int i = 0; zero_rows_ > 0 && i < m_; ++i) {
    if (row_scale_(i) != 0) continue;
    const Scalar tol = Scalar(settings_.feasibility_tol);
    if (lbA_(i) > tol * tolScale(lbA_(i)) || ubA_(i) < -tol * tolScale(ubA_(i))) {
      z_.setZero();
      z_pre_.setZero();
      return QpStatus::Infeasible;
    }
  }
  info_.factorisation_reused = reuse_factor;
  if (!reuse_factor) {
    rebuild();
    syncWorkingSetCodes();
  }
  refreshInSet();
  h_eff_ = h_;
  if (delta_ > 0) {
    // First proximal centre: the previous solution when hot, else the origin.
    if (!reuse_factor)
      z_prev_.setZero();
    else
      z_prev_ = z_;
    h_eff_.noalias() -= delta_ * z_prev_;
  }
  QpStatus st = QpStatus::Optimal;
  for (int round = 0;; ++round) {
    info_.proximal_iterations = round + 1;
    computePoint();
    dropNegativeMultipliers();
    st = iterate();
    // Refinement: the working set drifts from n_k'z = b_k through round-off in long runs;
    // recompute its exact point and resume the iterations if anything became violated.
    for (int refine = 0; st == QpStatus::Optimal && refine < 3 && workingSetDrift(); ++refine) {
      computePoint();
      dropNegativeMultipliers();
      st = iterate();
    }
    if (st != QpStatus::Optimal || delta_ == 0) break;
    const Scalar step = (z_ - z_prev_).template lpNorm<Eigen::Infinity>();
    const Scalar ref = std::max({Scalar(1), h_.template lpNorm<Eigen::Infinity>(),
                                 (H_ * z_).template lpNorm<Eigen::Infinity>()});
    if (delta_ * step <= Scalar(settings_.proximal_tol) * ref) break;
    if (round + 1 >= settings_.max_proximal_iterations || outOfBudget()) {
      st = QpStatus::IterationLimit;
      break;
    }
    z_prev_ = z_;
    h_eff_ = h_;
    h_eff_.noalias() -= delta_ * z_prev_;
  }
  has_ws_ = true;
  return st;
}

template <int NV, int NC, typename Scalar>
QpStatus ActiveSetQp<NV, NC, Scalar>::finish(QpStatus st, Clock::time_point t0) noexcept {
  if (has_factor_) ensureAz();
  info_.status = st;
  info_.rows_referenced = has_factor_ && a_ref_ != nullptr;
  if (st == QpStatus::InvalidInput) {
    info_.solve_time_us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    return st;
  }
  if (st == QpStatus::NumericalFailure && !has_factor_) {
    has_ws_ = false;
    info_.solve_time_us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    return st;
  }
  computeOutputs();
  if (st == QpStatus::NumericalFailure || st == QpStatus::Infeasible) {
    // Do not warm start from a broken state.
    qr_valid_ = false;
  }
  // Never label a point Optimal that fails the certificate.
  if (st == QpStatus::Optimal) {
    const double ptol = 1e3 * settings_.feasibility_tol, dtol = settings_.optimality_tol;
    if (!(info_.primal_feasibility <= ptol) || !(info_.dual_feasibility <= dtol) ||
        !(info_.stationarity <= dtol) || !(info_.complementarity <= dtol) ||
        !((z_.array() * Scalar(0)).sum() == Scalar(0)) ||   // z finite
        !((Az_.array() * Scalar(0)).sum() == Scalar(0))) {  // so A z (declared rows: A too)
      info_.status = st = QpStatus::NumericalFailure;
      qr_valid_ = false;
    }
  }
  info_.solve_time_us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
  return st;
}

template <int NV, int NC, typename Scalar>
QpStatus ActiveSetQp<NV, NC, Scalar>::retryCold(QpStatus st, Clock::time_point t0) noexcept {
  if (st != QpStatus::NumericalFailure || !settings_.retry_cold || !info_.warm_started ||
      !has_factor_ || outOfBudget()) {
    return st;
  }
  ws_.setZero();
  has_ws_ = false;
  qr_valid_ = false;
  info_.retried_cold = true;
  return finish(run(/*reuse_factor=*/false), t0);
}

}  // namespace pnmpc::qp

// Linking pnmpc's internal library pnmpc_qp_prebuilt (cmake/pnmpcControllers.cmake) defines
// PNMPC_PREBUILT_QP: the dynamic-size solver, which the controllers and most tests use, is then
// compiled once there instead of in every translation unit (~10 CPU-s each at -O3). A consumer
// of the installed headers does not define it and instantiates what it uses.
#ifdef PNMPC_PREBUILT_QP
extern template class pnmpc::qp::ActiveSetQp<Eigen::Dynamic, Eigen::Dynamic, double>;
#endif
