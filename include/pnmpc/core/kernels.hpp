// Dense kernels of the condensing and the linearisation on raw column-major storage.
//
// Why: every fixed-size Eigen product is its own template instantiation (about half a second of
// GCC front-end time each at -O3), and the condensing of one problem used a dozen of them, per
// problem type. These kernels are shared by every problem type: one copy per translation unit,
// whatever the number of problems it instantiates. They are templates only through an unused
// defaulted parameter (`template <int = 0>`), so that a unit that includes this header and never
// calls them (one that uses a controller compiled elsewhere) does not instantiate Eigen's GEMM.
// The GEMMs and GEMVs are our own register-blocked kernels (below). Nothing here allocates.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <type_traits>
#include <utility>

namespace pnmpc::detail {

using ConstMapX = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>>;
using MapX = Eigen::Map<Eigen::MatrixXd, 0, Eigen::OuterStride<>>;

namespace kernel {

using Packet = Eigen::internal::packet_traits<double>::type;
using HalfPacket = Eigen::internal::packet_traits<double>::half;
constexpr int kP = int(sizeof(Packet) / sizeof(double));      ///< doubles per packet
constexpr int kH = int(sizeof(HalfPacket) / sizeof(double));  ///< doubles per half packet

// f(std::integral_constant<int, I>) for I = 0 .. N-1, unrolled in the source.
template <class F, int... I>
EIGEN_STRONG_INLINE void unrollImpl(F&& f, std::integer_sequence<int, I...>) noexcept {
  (f(std::integral_constant<int, I>{}), ...);
}
template <int N, class F>
EIGEN_STRONG_INLINE void unroll(F&& f) noexcept {
  unrollImpl(f, std::make_integer_sequence<int, N>{});
}

// One register block of C (RP packets Pk of rows x NC columns) = [C0 +] A B over the k columns of
// A (C0: null, or the block's addend, laid out as C; C0 = C accumulates in place): RP * NC
// accumulators, RP packet loads and NC broadcasts per column of A. Nothing is packed:
// at the condensing's sizes both operands stay in L1. B's entries are only broadcast, so B may
// as well be read transposed (TransB: C = [C +] A B' for B of NC x k), without a copy. Neg:
// C = [C] - A B (A's packets negated as they are loaded, two negations per 12 FMAs).
template <typename Pk, int RP, int NC, bool TransB = false, bool Neg = false>
inline void blockNN(int k, const double* A, int lda, const double* B, int ldb, const double* C0,
                    double* C, int ldc) noexcept {
  using namespace Eigen::internal;
  constexpr int kS = int(sizeof(Pk) / sizeof(double));
  // Every access to the accumulators has a constant index (the loops over them are unrolled in
  // the source), so that GCC keeps them in registers: with loops, it kept them in a stack array
  // (zeroed by a memset call) and moved them to and from registers around the k loop, about 50
  // cycles per block on blocks of 16 columns.
  Pk c[RP][NC];
  unroll<NC>([&](auto j) {
    unroll<RP>([&](auto r) { c[r][j] = C0 ? ploadu<Pk>(C0 + j * ldc + r * kS) : pset1<Pk>(0.0); });
  });
  for (int l = 0; l < k; ++l) {
    Pk a[RP];
    unroll<RP>([&](auto r) {
      a[r] = Neg ? pnegate(ploadu<Pk>(A + l * lda + r * kS)) : ploadu<Pk>(A + l * lda + r * kS);
    });
    unroll<NC>([&](auto j) {
      const Pk b = pset1<Pk>(TransB ? B[j + l * ldb] : B[l + j * ldb]);
      unroll<RP>([&](auto r) { c[r][j] = pmadd(a[r], b, c[r][j]); });
    });
  }
  unroll<NC>([&](auto j) { unroll<RP>([&](auto r) { pstoreu(C + j * ldc + r * kS, c[r][j]); }); });
}

// Register blocking. With 16 vector registers (SSE, AVX2) a block is 2 packets of rows by 6
// columns: its 12 accumulators, the 2 packets of A and one broadcast of B stay in registers. The
// 3 x 4 blocks used before needed all 16, and GCC then read A from memory at every FMA (16 loads
// per 12 FMAs): on the condensing's shapes they took 1.4-2.1x as long (Zen 2, session 15).
// AVX-512 (32 registers) takes blocks of 3 packets by 8 columns (24 accumulators, 3 packets of
// A, one broadcast): per column of A, 11 loads for 24 FMAs. With the 3 x 4 blocks used before
// (7 loads for 12 FMAs) the controllers' steps took 1.07-1.10x as long (12 columns for the blocks
// of 2 packets and fewer were level with 8; Zen 5 class EPYC, session 18, scripts/ab.sh).
constexpr int kRowPackets = kP <= 4 ? 2 : 3;
constexpr int kBlockCols = kP <= 4 ? 6 : 8;

// The r remaining columns (1 <= r <= NC) as one block of r columns.
template <typename Pk, int RP, int NC, bool TransB, bool Neg>
inline void remainderCols(int r, int k, const double* A, int lda, const double* B, int ldb,
                          const double* C0, double* C, int ldc) noexcept {
  if constexpr (NC > 0) {
    if (r == NC)
      blockNN<Pk, RP, NC, TransB, Neg>(k, A, lda, B, ldb, C0, C, ldc);
    else
      remainderCols<Pk, RP, NC - 1, TransB, Neg>(r, k, A, lda, B, ldb, C0, C, ldc);
  }
}

// RP packets Pk of rows of C, all n columns, kBlockCols at a time.
template <int RP, typename Pk = Packet, bool TransB = false, bool Neg = false>
inline void rowBlockNN(int n, int k, const double* A, int lda, const double* B, int ldb,
                       const double* C0, double* C, int ldc) noexcept {
  const long jstep = TransB ? 1 : ldb;  // B's offset per column of C
  int j = 0;
  for (; j + kBlockCols <= n; j += kBlockCols)
    blockNN<Pk, RP, kBlockCols, TransB, Neg>(k, A, lda, B + j * jstep, ldb,
                                             C0 ? C0 + j * ldc : nullptr, C + j * ldc, ldc);
  if (j < n)
    remainderCols<Pk, RP, kBlockCols - 1, TransB, Neg>(
        n - j, k, A, lda, B + j * jstep, ldb, C0 ? C0 + j * ldc : nullptr, C + j * ldc, ldc);
}

// The remaining rows [i, m) (fewer than a packet), scalar. Not inlined: inlined with the
// constant sizes of one call site, GCC -O3 warns about iterations that the row blocks exclude.
template <bool TransB, bool Neg = false>
EIGEN_DONT_INLINE void tailRows(int i, int m, int n, int k, const double* A, int lda,
                                const double* B, int ldb, const double* C0, double* C,
                                int ldc) noexcept {
  const long bl = TransB ? ldb : 1, bj = TransB ? 1 : ldb;  // strides of B along l and j
  for (; i < m; ++i)
    for (int j = 0; j < n; ++j) {
      double s = C0 ? C0[i + j * ldc] : 0.0;
      for (int l = 0; l < k; ++l)
        s += (Neg ? -A[i + l * lda] : A[i + l * lda]) * B[l * bl + j * bj];
      C[i + j * ldc] = s;
    }
}

}  // namespace kernel

// The GEMMs are register-blocked on Eigen's packets (SSE, AVX, AVX-512, NEON alike), in blocks
// of kRowPackets (2, AVX-512: 3) or fewer packets of rows by kBlockCols (6, AVX-512: 8) or fewer
// columns, then one half packet where that is smaller (AVX-512), with the remaining rows scalar. At
// the condensing's sizes they ran 1.3-1.4x faster than Eigen's blocked GEMM with 16-32 rows and k =
// 16-26, whose packing and edge kernels dominate there, and 1.08x with 42 rows (Zen 2, AVX2, -O3;
// docs/control.md "Speed").

namespace kernel {
// The row blocks of m rows, in the order the GEMMs take them: block(rp, pk, i) for rows [i, i +
// rp packets pk) (rp a std::integral_constant): kRowPackets packets at a time, then one block of
// 2 (AVX-512) or 1 packet and one half packet (AVX-512: four rows as one AVX packet) where they
// fit. Returns the first of the remaining rows (fewer than a half packet), left to tailRows.
template <class Block>
inline int rowBlocks(int m, Block&& block) noexcept {
  int i = 0;
  for (; i + kRowPackets * kP <= m; i += kRowPackets * kP)
    block(std::integral_constant<int, kRowPackets>{}, Packet{}, i);
  if (kRowPackets > 2 && i + 2 * kP <= m) {
    block(std::integral_constant<int, 2>{}, Packet{}, i);
    i += 2 * kP;
  } else if (i + kP <= m) {
    block(std::integral_constant<int, 1>{}, Packet{}, i);
    i += kP;
  }
  if (kH < kP && i + kH <= m) {
    block(std::integral_constant<int, 1>{}, HalfPacket{}, i);
    i += kH;
  }
  return i;
}

// C = [C0 +] A B (TransB false) or A B' (true) by row blocks, as gemmNN / gemmNT describe (C0:
// null, or the addend with C's layout; C0 = C accumulates); Neg: C = [C0] - A B (or A B').
template <bool TransB, bool Neg = false>
inline void gemmNB(int m, int n, int k, const double* A, int lda, const double* B, int ldb,
                   const double* C0, double* C, int ldc) noexcept {
  if (m <= 0 || n <= 0) return;
  const int i = rowBlocks(m, [&](auto rp, auto pk, int i0) {
    rowBlockNN<decltype(rp)::value, decltype(pk), TransB, Neg>(n, k, A + i0, lda, B, ldb,
                                                               C0 ? C0 + i0 : nullptr, C + i0, ldc);
  });
  if (i < m) tailRows<TransB, Neg>(i, m, n, k, A, lda, B, ldb, C0, C, ldc);
}
}  // namespace kernel

/// C (m x n, leading dimension ldc) = [C +] A B, A (m x k, lda), B (k x n, ldb).
template <int = 0>
EIGEN_DONT_INLINE void gemmNN(int m, int n, int k, const double* A, int lda, const double* B,
                              int ldb, double* C, int ldc, bool accumulate) noexcept {
  kernel::gemmNB<false>(m, n, k, A, lda, B, ldb, accumulate ? C : nullptr, C, ldc);
}

/// C (m x n, ldc) = [C +] A B', A (m x k, lda), B (n x k, ldb): the condensing's products with
/// the transposes of A_k and Cx_k, which it then need not form (B is only broadcast).
template <int = 0>
EIGEN_DONT_INLINE void gemmNT(int m, int n, int k, const double* A, int lda, const double* B,
                              int ldb, double* C, int ldc, bool accumulate) noexcept {
  kernel::gemmNB<true>(m, n, k, A, lda, B, ldb, accumulate ? C : nullptr, C, ldc);
}

/// C (m x n, ldc) = C0 + A B' with C0 laid out as C (same leading dimension, another matrix):
/// the condensing's K_k = Z_k + [A B]'(W [A B]), which so needs no copy of Z_k into K_k first.
template <int = 0>
EIGEN_DONT_INLINE void gemmNTAdd(int m, int n, int k, const double* A, int lda, const double* B,
                                 int ldb, const double* C0, double* C, int ldc) noexcept {
  kernel::gemmNB<true>(m, n, k, A, lda, B, ldb, C0, C, ldc);
}

/// C (m x n, ldc) -= A B', A (m x k, lda), B (n x k, ldb): the Cholesky's panel update, whose B
/// is rows of A itself (so it needs no negated copy).
template <int = 0>
EIGEN_DONT_INLINE void gemmNTSub(int m, int n, int k, const double* A, int lda, const double* B,
                                 int ldb, double* C, int ldc) noexcept {
  kernel::gemmNB<true, true>(m, n, k, A, lda, B, ldb, C, C, ldc);
}

/// Structure of the `Rows` rows of a column-major block M (leading dimension ld, `cols`
/// columns): unit[i] (when given) = c when row i is e_c' exactly (one entry 1, the others 0),
/// else -1;
/// reach[i] = 1 + the column of its last nonzero (NaN counts as nonzero), 0 for a zero row;
/// single[i] (when given) = c when row i has one nonzero entry, in column c, whatever its value
/// (a unit row is such a row), else -1.
/// Column by column on packets of rows (counts and last column held as doubles, compares as
/// masks): 67 ns for 16 x 16 against 295 for the scalar loop with integer counters, which GCC
/// does not vectorise (Zen 2).
template <int Rows>
void rowStructure(const double* M, int ld, int cols, int* unit, int* reach,
                  int* single = nullptr) noexcept {
  using namespace Eigen::internal;
  using kernel::Packet;
  constexpr int kP = kernel::kP, kNp = Rows / kP, kR0 = kNp * kP, kPk = kNp > 0 ? kNp : 1;
  constexpr int kTail = Rows - kR0 + 1;
  const Packet zero = pset1<Packet>(0.0), one = pset1<Packet>(1.0);
  Packet nz[kPk], ones[kPk], last[kPk];
  for (int p = 0; p < kNp; ++p) {
    nz[p] = zero;
    ones[p] = zero;
    last[p] = pset1<Packet>(-1.0);
  }
  double nz_t[kTail], ones_t[kTail], last_t[kTail];
  for (int i = 0; i < kTail; ++i) {
    nz_t[i] = 0.0;
    ones_t[i] = 0.0;
    last_t[i] = -1.0;
  }
  for (int j = 0; j < cols; ++j) {
    const double* c = M + long(j) * ld;
    const Packet jj = pset1<Packet>(double(j));
    for (int p = 0; p < kNp; ++p) {
      const Packet v = ploadu<Packet>(c + p * kP);
      const Packet is_zero = pcmp_eq(v, zero);
      nz[p] = padd(nz[p], pandnot(one, is_zero));
      ones[p] = padd(ones[p], pand(one, pcmp_eq(v, one)));
      last[p] = pselect(is_zero, last[p], jj);
    }
    for (int i = kR0; i < Rows; ++i) {
      const bool is_zero = c[i] == 0.0;
      nz_t[i - kR0] += is_zero ? 0.0 : 1.0;
      ones_t[i - kR0] += c[i] == 1.0 ? 1.0 : 0.0;
      last_t[i - kR0] = is_zero ? last_t[i - kR0] : double(j);
    }
  }
  double n[Rows], o[Rows], l[Rows];
  for (int p = 0; p < kNp; ++p) {
    pstoreu(n + p * kP, nz[p]);
    pstoreu(o + p * kP, ones[p]);
    pstoreu(l + p * kP, last[p]);
  }
  for (int i = kR0; i < Rows; ++i) {
    n[i] = nz_t[i - kR0];
    o[i] = ones_t[i - kR0];
    l[i] = last_t[i - kR0];
  }
  for (int i = 0; i < Rows; ++i) reach[i] = int(l[i]) + 1;
  if (unit != nullptr)
    for (int i = 0; i < Rows; ++i) unit[i] = n[i] == 1.0 && o[i] == 1.0 ? int(l[i]) : -1;
  if (single != nullptr)
    for (int i = 0; i < Rows; ++i) single[i] = n[i] == 1.0 ? int(l[i]) : -1;
}

/// The same for the `Rows` rows of M stored as the columns of Mt = M' (row i of M is the `cols`
/// contiguous entries at Mt + i * ld): the condensing's A_k, kept as [A B]'. Row by row on
/// packets of its entries, each row's counts and last column reduced across the lanes.
template <int Rows>
void rowStructureT(const double* Mt, int ld, int cols, int* unit, int* reach,
                   int* single = nullptr) noexcept {
  using namespace Eigen::internal;
  using kernel::Packet;
  constexpr int kP = kernel::kP;
  const Packet zero = pset1<Packet>(0.0), one = pset1<Packet>(1.0), step = pset1<Packet>(kP);
  Packet lane0;
  {
    double l[kP];
    for (int i = 0; i < kP; ++i) l[i] = double(i);
    lane0 = ploadu<Packet>(l);
  }
  const int cp = cols / kP * kP;
  for (int i = 0; i < Rows; ++i) {
    const double* r = Mt + long(i) * ld;
    Packet nz = zero, ones = zero, last = pset1<Packet>(-1.0), jj = lane0;
    for (int j = 0; j < cp; j += kP) {
      const Packet v = ploadu<Packet>(r + j);
      const Packet is_zero = pcmp_eq(v, zero);
      nz = padd(nz, pandnot(one, is_zero));
      ones = padd(ones, pand(one, pcmp_eq(v, one)));
      last = pselect(is_zero, last, jj);
      jj = padd(jj, step);
    }
    double n = predux(nz), o = predux(ones), l = predux_max(last);
    for (int j = cp; j < cols; ++j) {
      const bool is_zero = r[j] == 0.0;
      n += is_zero ? 0.0 : 1.0;
      o += r[j] == 1.0 ? 1.0 : 0.0;
      l = is_zero ? l : double(j);
    }
    reach[i] = int(l) + 1;
    if (unit != nullptr) unit[i] = n == 1.0 && o == 1.0 ? int(l) : -1;
    if (single != nullptr) single[i] = n == 1.0 ? int(l) : -1;
  }
}

namespace kernel {

// y[0, RP packets) += A x over the k columns of A: two sets of RP accumulators, for the even and
// the odd columns, so that each chain of dependent FMAs is k / 2 long (a chain of 16 alone is
// about 80 cycles of FMA latency on Zen 2).
template <int RP, typename Pk = Packet>
inline void gemvRowBlock(int k, const double* A, int lda, const double* x, double* y) noexcept {
  using namespace Eigen::internal;
  constexpr int kS = int(sizeof(Pk) / sizeof(double));
  Pk e[RP], o[RP];
  for (int r = 0; r < RP; ++r) {
    e[r] = ploadu<Pk>(y + r * kS);
    o[r] = pset1<Pk>(0.0);
  }
  int j = 0;
  for (; j + 2 <= k; j += 2) {
    const double* a = A + long(j) * lda;
    const Pk x0 = pset1<Pk>(x[j]), x1 = pset1<Pk>(x[j + 1]);
    for (int r = 0; r < RP; ++r) {
      e[r] = pmadd(ploadu<Pk>(a + r * kS), x0, e[r]);
      o[r] = pmadd(ploadu<Pk>(a + lda + r * kS), x1, o[r]);
    }
  }
  if (j < k) {
    const double* a = A + long(j) * lda;
    const Pk x0 = pset1<Pk>(x[j]);
    for (int r = 0; r < RP; ++r) e[r] = pmadd(ploadu<Pk>(a + r * kS), x0, e[r]);
  }
  for (int r = 0; r < RP; ++r) pstoreu(y + r * kS, padd(e[r], o[r]));
}

// out[0, 4) = the dot products of x with the four vectors a, a + ld, a + 2 ld, a + 3 ld over
// their first len entries: four packet accumulators sharing each packet of x, then the scalar
// tail. The columns of gemvT and the row groups of the QP's row-prefix product.
template <typename Scalar>
inline void dot4(int len, const Scalar* a, long ld, const Scalar* x, Scalar* out) noexcept {
  using namespace Eigen::internal;
  using P = typename packet_traits<Scalar>::type;
  constexpr int W = packet_traits<Scalar>::size;
  const Scalar *a0 = a, *a1 = a + ld, *a2 = a + 2 * ld, *a3 = a + 3 * ld;
  P s0 = pset1<P>(Scalar(0)), s1 = s0, s2 = s0, s3 = s0;
  int l = 0;
  for (; l + W <= len; l += W) {
    const P xl = ploadu<P>(x + l);
    s0 = pmadd(ploadu<P>(a0 + l), xl, s0);
    s1 = pmadd(ploadu<P>(a1 + l), xl, s1);
    s2 = pmadd(ploadu<P>(a2 + l), xl, s2);
    s3 = pmadd(ploadu<P>(a3 + l), xl, s3);
  }
  Scalar t0 = predux(s0), t1 = predux(s1), t2 = predux(s2), t3 = predux(s3);
  for (; l < len; ++l) {
    t0 += a0[l] * x[l];
    t1 += a1[l] * x[l];
    t2 += a2[l] * x[l];
    t3 += a3[l] * x[l];
  }
  out[0] = t0;
  out[1] = t1;
  out[2] = t2;
  out[3] = t3;
}

}  // namespace kernel

// The GEMVs of the condensing, the feedback and the recovery (m, k = 4-26, about 200 calls per
// step): packet kernels without set-up. Eigen's general GEMV, which they replace, took about
// 4 % of the quad's step (perf, Zen 2); these take about 3.7 %, and the step 0.986-0.991 of
// its time (scripts/ab.sh): their operands, the nodes' blocks, come from L2.

/// y (m) += A x, A (m x k, lda).
template <int = 0>
EIGEN_DONT_INLINE void gemvN(int m, int k, const double* A, int lda, const double* x,
                             double* y) noexcept {
  using kernel::kP;
  if (m <= 0 || k <= 0) return;
  int i = 0;
  for (; i + 4 * kP <= m; i += 4 * kP) kernel::gemvRowBlock<4>(k, A + i, lda, x, y + i);
  switch ((m - i) / kP) {
    case 3:
      kernel::gemvRowBlock<3>(k, A + i, lda, x, y + i);
      i += 3 * kP;
      break;
    case 2:
      kernel::gemvRowBlock<2>(k, A + i, lda, x, y + i);
      i += 2 * kP;
      break;
    case 1:
      kernel::gemvRowBlock<1>(k, A + i, lda, x, y + i);
      i += kP;
      break;
    default:
      break;
  }
  if (kernel::kH < kP && i + kernel::kH <= m) {  // AVX-512: four rows as one AVX packet
    kernel::gemvRowBlock<1, kernel::HalfPacket>(k, A + i, lda, x, y + i);
    i += kernel::kH;
  }
  for (; i < m; ++i) {
    double s = 0.0;
    for (int j = 0; j < k; ++j) s += A[i + long(j) * lda] * x[j];
    y[i] += s;
  }
}

/// y (m) += A' x, A (k x m, lda).
template <int = 0>
EIGEN_DONT_INLINE void gemvT(int m, int k, const double* A, int lda, const double* x,
                             double* y) noexcept {
  if (m <= 0 || k <= 0) return;
  int i = 0;
  for (; i + 4 <= m; i += 4) {
    double t[4];
    kernel::dot4(k, A + long(i) * lda, long(lda), x, t);
    for (int r = 0; r < 4; ++r) y[i + r] += t[r];
  }
  for (; i < m; ++i) {
    const double* a = A + long(i) * lda;
    double s = 0.0;
    for (int l = 0; l < k; ++l) s += a[l] * x[l];
    y[i] += s;
  }
}

/// Finiteness of many arrays at once: add() ORs the bits of p - p over each (+0, all bits zero,
/// for a finite entry; NaN for inf and NaN), finite() reduces once: some bit set (a NaN lane)
/// means an entry was not finite. The chain through the accumulators is a bitwise OR (one cycle)
/// instead of the FMA of p * 0 (five cycles on Zen 2: with four accumulators of FMAs this pass
/// was still about a third of the seed configuration's linearisation outside its calls, perf,
/// session 14). add() is inlined, so that the condensing's seven checks per node cost no calls:
/// with one call per array they took 2.1 % of the quad's whole step (about 70 cycles per call
/// for 16 x 20 blocks, Zen 2). A hand-written scalar sum (one serial chain) or
/// ArrayXd::allFinite() (a scalar boolean reduction) are slower still.
class FiniteSum {
 public:
  FiniteSum() noexcept {
    for (kernel::Packet& a : s_) a = Eigen::internal::pset1<kernel::Packet>(0.0);
  }
  void add(const double* p, int n) noexcept {
    using namespace Eigen::internal;
    using kernel::kP;
    int i = 0;
    for (; i + 4 * kP <= n; i += 4 * kP) {
      const kernel::Packet a = ploadu<kernel::Packet>(p + i),
                           b = ploadu<kernel::Packet>(p + i + kP);
      const kernel::Packet c = ploadu<kernel::Packet>(p + i + 2 * kP);
      const kernel::Packet d = ploadu<kernel::Packet>(p + i + 3 * kP);
      s_[0] = por(s_[0], psub(a, a));
      s_[1] = por(s_[1], psub(b, b));
      s_[2] = por(s_[2], psub(c, c));
      s_[3] = por(s_[3], psub(d, d));
    }
    for (; i + kP <= n; i += kP) {
      const kernel::Packet a = ploadu<kernel::Packet>(p + i);
      s_[0] = por(s_[0], psub(a, a));
    }
    for (; i < n; ++i) tail_ += p[i] * 0.0;
  }
  bool finite() const noexcept {
    using namespace Eigen::internal;
    return predux(por(por(s_[0], s_[1]), por(s_[2], s_[3]))) + tail_ == 0.0;
  }

 private:
  kernel::Packet s_[4];
  double tail_ = 0.0;
};

/// True when all n entries are finite (one FiniteSum).
template <int = 0>
EIGEN_DONT_INLINE bool allFinite(const double* p, int n) noexcept {
  FiniteSum f;
  f.add(p, n);
  return f.finite();
}

}  // namespace pnmpc::detail
