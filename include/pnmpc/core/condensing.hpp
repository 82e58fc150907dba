// Gauss-Newton linearisation and full condensing of the multiple-shooting OCP of core/ocp.hpp.
//
// At the stored trajectory (xbar_k, ubar_k) the QP in the tangent space reads
//
//   min  sum_k 1/2 dx'Q dx + du'S dx + 1/2 du'R du + q'dx + r'du  +  1/2 dx_N'Q_N dx_N + q_N'dx_N
//   s.t. dx_0 = dx0 (= x0 ⊟ xbar_0),  dx_k+1 = A_k dx_k + B_k du_k + d_k   (d_k: shooting gap)
//        lo_k - c_k <= Cx_k dx_k + Cu_k du_k <= hi_k - c_k,   ulo_k - ubar_k <= du_k <= ...
//
// with Q = Jx'W Jx, S = Ju'W Jx, R = Ju'W Ju (+ regularisation), q = Jx'W r, r = Ju'W r.
// Eliminating the states, dx_k = Phi_k0 dx0 + sum_j<k G_kj du_j + e_k (e: free response of the
// gaps), gives the dense QP in du with the initial deviation dx0 kept explicit:
//
//   min 1/2 du'H du + (h0 + Hx0 dx0)'du   s.t.  lb <= du <= ub,
//       lbA0 + Cx0 dx0 <= A du <= ubA0 + Cx0 dx0.
//
// Matrix phase (condense(), O(N^2) blocks): the backward recursion W_N = Q_N,
// W_k = Q_k + A_k'W_k+1 A_k, M_k = S_k + B_k'W_k+1 A_k gives the lower block rows
//   H_kj = M_k G_kj (j < k),  H_kk = R_k + B_k'W_k+1 B_k,  Hx0_k = M_k Phi_k0,
// and the forward sweep on the transposes Tt_k = [G_k0 .. G_k,k-1]', Tt_k+1 = [Tt_k A_k'; B_k'],
// with the free response e_k+1 = A_k e_k + d_k beside it: per node, Tt_k [A_k' M_k' Cx_k'] gives
// Tt_k+1, the block column of H above the diagonal and the stage's rows of A (row-major), each in
// its place. Rows of A_k and Cx_k with one entry (the unit rows, one entry 1, and the seed
// configuration's gamma-dependent rate rows) are scaled copies and the other rows multiply only
// the columns they reach (productByColumns). The vector h0 follows from the adjoint
// mu_N = Q_N e_N + q_N, mu_k = Q_k e_k + q_k + A_k'mu_k+1, h0_k = r_k + S_k e_k + B_k'mu_k+1.
// Hx0 (Hx0_k = M_k Phi_k0) and Cx0 (= -Cx_k Phi_k0) are not formed: the feedback phase
// (embed()) applies them to dx0 by the free propagation x_k+1 = A_k x_k (N small GEMVs, less
// than forming Phi_k0 costs in the matrix phase); expand() recovers dx.
//
// General rows are scaled to unit Euclidean norm (row_scale), so A, lbA0, ubA0 (and Cx0) are in
// scaled units; multiply QP row duals by row_scale to return to the problem's units. A row with
// no input dependence (|row| below kDropTol: rows of c_0 not touching u_0, and any other row
// unreachable by the inputs) is fixed by x0: it is dropped (zero row, infinite bounds).
//
// Invariant: all storage is sized in the constructor; linearize(), condense(), embed() and
// expand() allocate nothing and are noexcept.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include "pnmpc/core/integrator.hpp"
#include "pnmpc/core/kernels.hpp"
#include "pnmpc/core/ocp.hpp"
#include "pnmpc/core/status.hpp"

namespace pnmpc {
namespace detail {

/// Z (Cols x Cols, leading dimension ldz) = J'W J and g = J'W r for a diagonal W = diag(w).
/// A unit row of J (a residual that is one coordinate: position, velocity, rate and input errors)
/// adds w_i to one diagonal entry of Z and w_i r_i to one entry of g; the other rows are gathered
/// as the columns of Jt (their transposes, contiguous) and Z = Jt (W Jt)' is one GEMM with B
/// transposed, which only broadcasts B (about half of the GTMR's rows are unit rows). Gathered
/// as rows for a GEMM of Jd' (W Jd) they took two strided copies each and the kernel's own
/// transposed copy of Jd: 2,000 instead of 1,760 cycles for the quad's 26 x 20 (Zen 2, session
/// 14). A GEMM over only the columns those rows reach, gathered, was not faster: at these sizes
/// the copies cost more than the FMAs. Without copies, the GEMM stops at a multiple of 8 when
/// those rows reach nothing past it (16 of 20 for the quad, whose other rows reach no input) and
/// the rest of Z is zeroed: the seed's 10 stages 1.46 -> 1.13 µs (session 25). The hexa's reach
/// (18 of 24) is not trimmed: rounded up to 20 (half a packet), its step ran 4 % slower.
/// declared_unit (Rows entries, may be null): unit rows the caller knows of (the problem's
/// stageUnitRows / terminalUnitRows, core/ocp.hpp): declared_unit[i] = c says row i is e_c', -1
/// says nothing; the row scan (detail::rowStructure, about 200 cycles for the GTMR's 22 x 20) is
/// then skipped and undeclared rows take the general path.
/// J may be row-major (a problem's optional row-major residual Jacobian, core/ocp.hpp): its rows
/// are then contiguous, and gathering one is a packet copy instead of Cols strided loads (the
/// seed's 9 non-unit rows of 20: about 130 TSC cycles per node).
template <int Rows, int Cols, int Options>
void gaussNewtonProduct(const Eigen::Matrix<double, Rows, Cols, Options>& J,
                        const Eigen::Matrix<double, Rows, 1>& w,
                        const Eigen::Matrix<double, Rows, 1>& r, double* Z, int ldz, double* g,
                        const int* declared_unit = nullptr) noexcept {
  Eigen::Matrix<double, Cols, Rows> Jt, WJt;
  Eigen::Matrix<double, Rows, 1> wr;
  int nd = 0;
  int scanned[Rows], reach[Rows];
  const int* unit = declared_unit;
  if (unit == nullptr) {
    if constexpr (bool(Options & Eigen::RowMajor))
      rowStructureT<Rows>(J.data(), Cols, Cols, scanned, reach);
    else
      rowStructure<Rows>(J.data(), Rows, Cols, scanned, reach);
    unit = scanned;
  }
  for (int i = 0; i < Rows; ++i) {
    if (unit[i] >= 0) continue;
    Jt.col(nd) = J.row(i).transpose();
    WJt.col(nd) = w(i) * Jt.col(nd);
    wr(nd) = w(i) * r(i);
    ++nd;
  }
  // When the general rows reach none of the columns past the last multiple of 8 below Cols (the
  // GTMR's inputs, 16 of 20, for the quad), the GEMM stops there and Z's rest is zeroed.
  constexpr int kTrim = (Cols - 1) / 8 * 8;
  int hi = Cols;
  if constexpr (kTrim >= 8) {
    bool zero = true;
    for (int c = 0; c < nd && zero; ++c)
      zero = !(Jt.col(c).template segment<Cols - kTrim>(kTrim).array() != 0.0).any();
    if (zero) hi = kTrim;
  }
  gemmNT(hi, hi, nd, Jt.data(), Cols, WJt.data(), Cols, Z, ldz, false);
  for (int c = 0; c < hi; ++c)
    for (int r = hi; r < Cols; ++r) Z[c * ldz + r] = 0.0;
  for (int c = hi; c < Cols; ++c)
    for (int r = 0; r < Cols; ++r) Z[c * ldz + r] = 0.0;
  for (int j = 0; j < Cols; ++j) g[j] = 0.0;
  gemvN(Cols, nd, Jt.data(), Cols, wr.data(), g);
  for (int i = 0; i < Rows; ++i) {
    if (unit[i] < 0) continue;
    Z[unit[i] * (ldz + 1)] += w(i);
    g[unit[i]] += w(i) * r(i);
  }
}

}  // namespace detail

template <class Problem>
class Condensing {
 public:
  using Dims = OcpDims<Problem>;
  static constexpr int kN = Dims::kN, kNx = Dims::kNx, kNdx = Dims::kNdx, kNu = Dims::kNu;
  static constexpr int kNr = Dims::kNr, kNrN = Dims::kNrN, kNc = Dims::kNc, kNcN = Dims::kNcN;
  static constexpr int kNv = Dims::kNv, kNg = Dims::kNg;
  static constexpr double kDropTol = 1e-12;
  using State = typename Dims::State;
  using Input = typename Dims::Input;
  using Tangent = typename Dims::Tangent;
  using Param = typename Dims::Param;
  template <int R>
  using Vec = Eigen::Matrix<double, R, 1>;
  template <int R, int C>
  using Mat = Eigen::Matrix<double, R, C>;
  template <int R, int C>
  using RowMat = typename Dims::template RowMat<R, C>;
  using MatrixX = Eigen::MatrixXd;
  using RowMatrixX = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using VectorX = Eigen::VectorXd;

  static constexpr int kNz = kNdx + kNu;  ///< (dx, du) of one node
  /// Most bounds and rows a Riccati step holds active (riccatiWorkingSet()); a larger working set
  /// goes to the condensed QP.
  static constexpr int kRiccatiRows = 32;
  /// Working-set codes (those of qp::ActiveSetQp): at the lower side, the upper, an equality.
  static constexpr int kWsLower = -1, kWsUpper = 1, kWsEquality = 2;

 private:
  // Whether the problem has the optional row-major residual members (core/ocp.hpp).
  template <class P>
  static auto rowMajorResidual(const P& p, int) noexcept
      -> decltype(p.stageResidual(0, std::declval<const State&>(), std::declval<const Input&>(),
                                  std::declval<const Param&>(), std::declval<Vec<kNr>&>(),
                                  std::declval<RowMat<kNr, kNz>&>()),
                  p.terminalResidual(std::declval<const State&>(), std::declval<const Param&>(),
                                     std::declval<Vec<kNrN>&>(),
                                     std::declval<RowMat<kNrN, kNdx>&>()),
                  std::true_type());
  template <class P>
  static std::false_type rowMajorResidual(const P&, long) noexcept;

 public:
  static constexpr bool kRowMajorResidual =
      decltype(rowMajorResidual(std::declval<const Problem&>(), 0))::value;

  /// Per-node linearisation (tangent space), fixed-size blocks, column-major but for [A B]: it
  /// is row-major, i.e. its data are [A B]' column-major (kNz x kNdx, leading dimension kNz), so
  /// that the backward recursion's products with it are GEMMs as stored (A'(W A) would need a
  /// transposed copy in gemmTN), the RK4's row-major sensitivity projects into it by row copies,
  /// and the forward sweep reads the rows of A (the columns of A') contiguously.
  struct Node {
    Eigen::Matrix<double, kNdx, kNz, Eigen::RowMajor> AB;  ///< [A B]
    Mat<kNz, kNz> Z;  ///< [Q S'; S R] (Gauss-Newton; terminal: Q_N top left, zero elsewhere)
    Mat<kNz, kNz> K;  ///< Z + [A B]'W_k+1 [A B] = [W_k *; M_k H_kk] (terminal: W_N = Q_N)
    Vec<kNdx> d, q, e, mu;
    Vec<kNu> r, ulo, uhi;
    Vec<kNz> g;  ///< [q; r]
    Mat<kNc, kNdx> Cx;
    Mat<kNc, kNu> Cu;
    Vec<kNc> c, lo, hi;
    // Riccati step (riccati(); K then holds P_k in its top left block instead of W_k):
    Mat<kNdx, kNu> Ft;  ///< F_k', the feedback gain of du_k = F_k dx_k + f_k
    Vec<kNu> f;         ///< feedforward
    Vec<kNdx> p;        ///< gradient of the cost-to-go at dx_k = 0
    Mat<kNu, kNu> L;    ///< Rh = L L' (lower triangle; the diagonal holds 1 / L_jj)
  };

  Condensing()
      : nodes_(kN + 1),
        zw_(kN + 1, Mat<kRiccatiRows, kNz>::Zero()),
        fw_(kN + 1, Mat<kRiccatiRows, kNu>::Zero()),
        H(kNv, kNv),
        h0(kNv),
        A(kNg, kNv),
        lbA0(kNg),
        ubA0(kNg),
        row_scale(kNg),
        row_dropped(kNg),
        row_length(kNg),
        lb(kNv),
        ub(kNv),
        tt_{MatrixX::Zero(kNv, kNdx), MatrixX::Zero(kNv, kNdx)},
        du0_(VectorX::Zero(kNv)),
        dx0_(kN + 1, Tangent::Zero()) {
    H.setZero();
    h0.setZero();
    A.setZero();
    lbA0.setZero();
    ubA0.setZero();
    row_scale.setOnes();
    row_dropped.setZero();
    row_length.setZero();
    lb.setZero();
    ub.setZero();
    for (Node& n : nodes_) {
      n.AB.setZero();
      n.Z.setZero();
      n.K.setZero();
      n.d.setZero();
      n.q.setZero();
      n.e.setZero();
      n.mu.setZero();
      n.r.setZero();
      n.ulo.setZero();
      n.uhi.setZero();
      n.g.setZero();
      n.Cx.setZero();
      n.Cu.setZero();
      n.c.setZero();
      n.lo.setZero();
      n.hi.setZero();
      n.Ft.setZero();
      n.f.setZero();
      n.p.setZero();
      n.L.setZero();
    }
    in_ws_.fill(0);
  }

  /// Linearises every node at (xs, us) with parameters ps: RK4 sensitivities and gaps, the
  /// Gauss-Newton cost terms (with `regularisation` added to R), constraints and input bounds.
  /// Returns the cost of the trajectory, NaN when something is not finite.
  double linearize(const Problem& problem, const Rk4<typename Problem::Model>& rk4,
                   const std::vector<State>& xs, const std::vector<Input>& us,
                   const std::vector<Param>& ps, double regularisation) noexcept {
    const auto& model = problem.model();
    double cost = 0.0;
    detail::FiniteSum finite;
    int unit_stage[kNr], unit_terminal[kNrN > 0 ? kNrN : 1];
    const bool declared = declaredUnitRows(problem, unit_stage, unit_terminal, 0);
    for (int k = 0; k < kN; ++k) {
      Node& n = nodes_[k];
      State xn;
      rk4.integrate(xs[k], us[k], xn, n.AB);
      model.difference(xn, xs[k + 1], n.d);
      Vec<kNr> r, w;
      problem.stageWeights(k, w);
      const auto product = [&](const auto& J) {  // J'WJ, J'Wr
        detail::gaussNewtonProduct(J, w, r, n.Z.data(), kNz, n.g.data(),
                                   declared ? unit_stage : nullptr);
      };
      if constexpr (kRowMajorResidual) {
        RowMat<kNr, kNz> J;
        problem.stageResidual(k, xs[k], us[k], ps[k], r, J);
        product(J);
      } else {
        Mat<kNr, kNdx> Jx;
        Mat<kNr, kNu> Ju;
        problem.stageResidual(k, xs[k], us[k], ps[k], r, Jx, Ju);
        Mat<kNr, kNz> J;
        J.template leftCols<kNdx>() = Jx;
        J.template rightCols<kNu>() = Ju;
        product(J);
      }
      n.Z.diagonal().template tail<kNu>().array() += regularisation;
      n.q = n.g.template head<kNdx>();
      n.r = n.g.template tail<kNu>();
      cost += 0.5 * (r.array().square() * w.array()).sum();
      problem.stageConstraints(k, xs[k], us[k], ps[k], n.c, n.lo, n.hi, n.Cx, n.Cu);
      problem.inputBounds(k, n.ulo, n.uhi);
      lb.template segment<kNu>(k * kNu) = n.ulo;
      ub.template segment<kNu>(k * kNu) = n.uhi;
      finite.add(n.AB.data(), kNdx * kNz);
      finite.add(n.d.data(), kNdx);
      finite.add(n.Z.data(), kNz * kNz);
      finite.add(n.g.data(), kNz);
      finite.add(n.c.data(), kNc);
      finite.add(n.Cx.data(), kNc * kNdx);
      finite.add(n.Cu.data(), kNc * kNu);
    }
    Node& t = nodes_[kN];
    Vec<kNrN> r, w;
    problem.terminalWeights(w);
    std::conditional_t<kRowMajorResidual, RowMat<kNrN, kNdx>, Mat<kNrN, kNdx>> Jx;
    problem.terminalResidual(xs[kN], ps[kN], r, Jx);
    detail::gaussNewtonProduct(Jx, w, r, t.Z.data(), kNz, t.q.data(),
                               declared ? unit_terminal : nullptr);
    t.K = t.Z;
    cost += 0.5 * (r.array().square() * w.array()).sum();
    problem.terminalConstraints(xs[kN], ps[kN], cN_, loN_, hiN_, CxN_);
    finite.add(t.Z.data(), kNz * kNz);
    finite.add(t.q.data(), kNdx);
    finite.add(cN_.data(), kNcN);
    finite.add(CxN_.data(), kNcN * kNdx);
    return finite.finite() ? cost : std::numeric_limits<double>::quiet_NaN();
  }

  /// Matrix phase and the dx0-independent vectors: H (full, symmetric), h0, A, lbA0, ubA0,
  /// row_scale, row_dropped, row_length (lb, ub are set by linearize()). Returns false when the
  /// result is not finite.
  bool condense() noexcept {
    // Backward: K_k = Z_k + [A B]'W_k+1 [A B] (costToGo) holds W_k, M_k and the diagonal block
    // of H.
    for (int k = kN - 1; k >= 0; --k) {
      Node& n = nodes_[k];
      costToGo(n, nodes_[k + 1].K.data(), true);
      H.block(k * kNu, k * kNu, kNu, kNu) = n.K.template bottomRightCorner<kNu, kNu>();
    }
    // Forward, on the transposes: Tt_k = [G_k0 .. G_k,k-1]' (k nu rows, kNdx columns) and the
    // free response e_k. Per node, Tt_k times [A'; M'; Cx']_k gives Tt_k+1 (before B_k' is
    // appended), the block column of H above its diagonal, and the stage's rows of A in A's
    // row-major storage, each written in place; A_k' (in [A B]') and Cx_k are read as stored
    // (gemmNN, gemmNT), neither transposed. Rows of A and Cx with one entry (the GTMR's thrust
    // rows, the seed's rate rows) are scaled column copies; the other rows go through GEMMs over
    // the leading columns they reach (the FoV rows: position and attitude, 6 of 16). The dx0 terms
    // (Phi_k0) are not formed: embed() propagates dx0 itself.
    double* tt = tt_[0].data();
    double* ttn = tt_[1].data();
    nodes_[0].e.setZero();
    for (int k = 0; k < kN; ++k) {
      Node& n = nodes_[k];
      const int nc = k * kNu;  // input columns reached by node k
      nodes_[k + 1].e = n.d;
      detail::gemvT(kNdx, kNdx, n.AB.data(), kNz, n.e.data(), nodes_[k + 1].e.data());
      if (nc > 0) {
        detail::rowStructureT<kNdx>(n.AB.data(), kNz, kNdx, nullptr, reach_, single_);
        productByColumns<true>(nc, tt, n.AB.data(), kNz, kNdx, ttn, kNv);
        // M_k' is the top right block of the symmetric K_k.
        detail::gemmNN(nc, kNu, kNdx, tt, kNv, n.K.data() + kNdx * kNz, kNz, H.data() + nc * kNv,
                       kNv, false);
      }
      for (int j = 0; j < kNdx; ++j)
        for (int u = 0; u < kNu; ++u) ttn[nc + u + j * kNv] = n.AB(j, kNdx + u);
      if constexpr (kNc > 0) {
        const int row = k * kNc;
        if (nc > 0) {
          detail::rowStructure<kNc>(n.Cx.data(), kNc, kNdx, nullptr, reach_, single_);
          productByColumns<false>(nc, tt, n.Cx.data(), kNc, kNc, A.data() + long(row) * kNv, kNv);
        }
        A.block(row, nc, kNc, kNu) = n.Cu;
        Vec<kNc> ce = n.c;
        detail::gemvN(kNc, kNdx, n.Cx.data(), kNc, n.e.data(), ce.data());
        for (int i = 0; i < kNc; ++i) {
          lbA0(row + i) = n.lo(i) - ce(i);
          ubA0(row + i) = n.hi(i) - ce(i);
        }
      }
      std::swap(tt, ttn);
    }
    if constexpr (kNcN > 0) {
      const int row = kN * kNc;
      detail::rowStructure<kNcN>(CxN_.data(), kNcN, kNdx, nullptr, reach_, single_);
      productByColumns<false>(kNv, tt, CxN_.data(), kNcN, kNcN, A.data() + long(row) * kNv, kNv);
      Vec<kNcN> ce = cN_;
      detail::gemvN(kNcN, kNdx, CxN_.data(), kNcN, nodes_[kN].e.data(), ce.data());
      for (int i = 0; i < kNcN; ++i) {
        lbA0(row + i) = loN_(i) - ce(i);
        ubA0(row + i) = hiN_(i) - ce(i);
      }
    }
    H.template triangularView<Eigen::StrictlyLower>() = H.transpose();
    // Adjoint for h0: [mu_k; h0_k] = [q; r]_k + [Q; S]_k e_k + [A B]_k' mu_k+1.
    Node& t = nodes_[kN];
    t.mu = t.q;
    detail::gemvN(kNdx, kNdx, t.Z.data(), kNz, t.e.data(), t.mu.data());
    for (int k = kN - 1; k >= 0; --k) {
      Node& n = nodes_[k];
      Vec<kNz> y = n.g;
      detail::gemvN(kNz, kNdx, n.Z.data(), kNz, n.e.data(), y.data());
      detail::gemvN(kNz, kNdx, n.AB.data(), kNz, nodes_[k + 1].mu.data(), y.data());
      n.mu = y.template head<kNdx>();
      h0.segment(k * kNu, kNu) = y.template tail<kNu>();
    }
    // A's rows are checked by their norms in scaleRows (zero beyond their reach by construction).
    const bool rows_finite = scaleRows();
    return rows_finite && detail::allFinite(H.data(), kNv * kNv) &&
           detail::allFinite(h0.data(), kNv);
  }

  /// Feedback vectors for the initial deviation dx0 (input bounds use lb, ub as stored):
  /// h = h0 + Hx0 dx0 and the row bounds b0 + Cx0 dx0 (scaled), with Hx0_k = M_k Phi_k0 and
  /// Cx0_k = -Cx_k Phi_k0 applied through the free propagation x_k+1 = A_k x_k, x_0 = dx0.
  void embed(const Tangent& dx0, VectorX& h, VectorX& lbA, VectorX& ubA) const noexcept {
    h = h0;
    lbA = lbA0;
    ubA = ubA0;
    Tangent x = dx0, xn;
    Vec<kNc> t;
    for (int k = 0; k < kN; ++k) {
      const Node& n = nodes_[k];
      detail::gemvN(kNu, kNdx, n.K.data() + kNdx, kNz, x.data(), h.data() + k * kNu);  // M_k x
      if (kNc > 0) {
        t.setZero();
        detail::gemvN(kNc, kNdx, n.Cx.data(), kNc, x.data(), t.data());
        for (int i = 0; i < kNc; ++i) {
          const double v = row_scale(k * kNc + i) * t(i);
          lbA(k * kNc + i) -= v;
          ubA(k * kNc + i) -= v;
        }
      }
      xn.setZero();
      detail::gemvT(kNdx, kNdx, n.AB.data(), kNz, x.data(), xn.data());
      x = xn;
    }
    if (kNcN > 0) {
      Vec<kNcN> tn = Vec<kNcN>::Zero();
      detail::gemvN(kNcN, kNdx, CxN_.data(), kNcN, x.data(), tn.data());
      for (int i = 0; i < kNcN; ++i) {
        const double v = row_scale(kN * kNc + i) * tn(i);
        lbA(kN * kNc + i) -= v;
        ubA(kN * kNc + i) -= v;
      }
    }
  }

  /// State deviations from dx0 and the input step du: dx_k+1 = A_k dx_k + B_k du_k + d_k.
  template <class D>
  void expand(const Tangent& dx0, const Eigen::MatrixBase<D>& du,
              std::vector<Tangent>& dx) const noexcept {
    dx[0] = dx0;
    for (int k = 0; k < kN; ++k) {
      const Node& n = nodes_[k];
      Vec<kNz> z;
      z.template head<kNdx>() = dx[k];
      z.template tail<kNu>() = du.template segment<kNu>(k * kNu);
      dx[k + 1] = n.d;
      detail::gemvT(kNdx, kNz, n.AB.data(), kNz, z.data(), dx[k + 1].data());
    }
  }

  /// Multipliers of the shooting equations (lambda_0: of x_0 = x0), lambda_N = Q_N dx_N + q_N -
  /// CxN'y_N, lambda_k = Q dx + S'du + q - Cx'y_k + A'lambda_k+1 (y: unscaled row duals).
  template <class DU, class DY>
  void dynamicsMultipliers(const std::vector<Tangent>& dx, const Eigen::MatrixBase<DU>& du,
                           const Eigen::MatrixBase<DY>& y_rows,
                           std::vector<Tangent>& lambda) const noexcept {
    const Node& t = nodes_[kN];
    lambda[kN] = t.q;
    detail::gemvN(kNdx, kNdx, t.Z.data(), kNz, dx[kN].data(), lambda[kN].data());
    if (kNcN > 0) lambda[kN].noalias() -= CxN_.transpose() * y_rows.segment(kN * kNc, kNcN);
    for (int k = kN - 1; k >= 0; --k) {
      const Node& n = nodes_[k];
      Vec<kNz> z;
      z.template head<kNdx>() = dx[k];
      z.template tail<kNu>() = du.template segment<kNu>(k * kNu);
      lambda[k] = n.q;
      detail::gemvN(kNdx, kNz, n.Z.data(), kNz, z.data(), lambda[k].data());  // Q dx + S'du
      if (kNc > 0) lambda[k].noalias() -= n.Cx.transpose() * y_rows.segment(k * kNc, kNc);
      detail::gemvN(kNdx, kNdx, n.AB.data(), kNz, lambda[k + 1].data(), lambda[k].data());
    }
  }

  /// Riccati recursion on the linearised nodes, the preparation of a step with no bound or row
  /// active (RtiSolver's Riccati step, core/rti.hpp): the backward products of condense() with
  /// the cost-to-go P_k+1 in place of W_k+1, no forward sweep, no condensed H or A:
  ///   K_k = Z_k + [A B]'P_k+1 [A B] = [Qh Sh'; Sh Rh],  [qh; rh] = g_k + [A B]'(P_k+1 d_k +
  ///   p_k+1), F_k = -Rh^-1 Sh,  f_k = -Rh^-1 rh,  P_k = Qh + Sh'F_k,  p_k = qh + Sh'f_k,
  /// from P_N = Q_N, p_N = q_N (with Rh = L L', V = L^-1 Sh: P_k = Qh - V'V, the update
  /// symmetric as computed). The pivots Rh_k are the diagonal blocks of the block LDL' of the
  /// condensed H in reverse order (u_N-1 first, the order of the QP's Cholesky), so they are
  /// all positive definite iff H is. Returns false when a pivot is not (pivot^2 of its Cholesky
  /// at most 1e-8 max(1, max diag Rh): the QP, which regularises near-singular H, is then the
  /// right tool) or when something is not finite. K_k is left holding P_k in its top left
  /// block and no Sh: condense() recomputes K from Z and [A B].
  bool riccati() noexcept {
    Node& t = nodes_[kN];
    t.p = t.q;
    double min_pivot = std::numeric_limits<double>::infinity(), max_diag = 1.0;
    detail::FiniteSum finite;
    for (int k = kN - 1; k >= 0; --k) {
      Node& n = nodes_[k];
      const Node& next = nodes_[k + 1];
      // K's blocks Qh (top left) and [St; Rh] (its last nu columns); Sh (bottom left), the
      // transpose of St, is not formed (16 % of the product's FMAs at the GTMR's sizes).
      costToGo(n, next.K.data(), false);
      Vec<kNdx> v = next.p;  // P_k+1 d_k + p_k+1
      detail::gemvN(kNdx, kNdx, next.K.data(), kNz, n.d.data(), v.data());
      Vec<kNz> g = n.g;
      detail::gemvN(kNz, kNdx, n.AB.data(), kNz, v.data(), g.data());
      // Rh = L L' (Cholesky, by hand: nu is small), from K's top right block St = Sh' (its
      // columns are contiguous): V' = St L^-T, F' = -V' L^-1 (so F = -Rh^-1 Sh), P -= V'V.
      double L[kNu][kNu], inv[kNu];
      for (int j = 0; j < kNu; ++j) {
        double d = n.K(kNdx + j, kNdx + j);
        max_diag = std::max(max_diag, std::abs(d));
        for (int i = 0; i < j; ++i) d -= L[j][i] * L[j][i];
        if (!(d > 0.0)) return false;
        min_pivot = std::min(min_pivot, d);
        L[j][j] = std::sqrt(d);
        inv[j] = 1.0 / L[j][j];
        for (int r = j + 1; r < kNu; ++r) {
          double v = n.K(kNdx + r, kNdx + j);
          for (int i = 0; i < j; ++i) v -= L[r][i] * L[j][i];
          L[r][j] = v * inv[j];
        }
      }
      for (int j = 0; j < kNu; ++j) {  // kept for riccatiWorkingSet()'s sweeps
        n.L(j, j) = inv[j];
        for (int r = j + 1; r < kNu; ++r) n.L(r, j) = L[r][j];
      }
      Mat<kNdx, kNu> Vt = n.K.template topRightCorner<kNdx, kNu>();
      Vec<kNu> y = g.template tail<kNu>();  // L^-1 rh
      for (int j = 0; j < kNu; ++j) {
        for (int i = 0; i < j; ++i) {
          Vt.col(j) -= L[j][i] * Vt.col(i);
          y(j) -= L[j][i] * y(i);
        }
        Vt.col(j) *= inv[j];
        y(j) *= inv[j];
      }
      // P_k = Qh - V'V, p_k = qh - V'(L^-1 rh); F' = -V' L^-1, f = -L^-T (L^-1 rh).
      // (Rank-one updates: Eigen's product here would be its packed GEMM, at 16 x 16 x 4 slower
      // than the FMAs it saves.)
      auto P = n.K.template topLeftCorner<kNdx, kNdx>();
      n.p = g.template head<kNdx>();
      for (int j = 0; j < kNu; ++j) {
        for (int c = 0; c < kNdx; ++c) P.col(c) -= Vt(c, j) * Vt.col(j);
        n.p -= y(j) * Vt.col(j);
      }
      for (int j = kNu - 1; j >= 0; --j) {
        n.Ft.col(j) = -Vt.col(j);
        for (int i = j + 1; i < kNu; ++i) {
          n.Ft.col(j) -= L[i][j] * n.Ft.col(i);
          y(j) += L[i][j] * n.f(i);
        }
        n.Ft.col(j) *= inv[j];
        n.f(j) = -y(j) * inv[j];
      }
      finite.add(n.Ft.data(), kNu * kNdx);
      finite.add(n.f.data(), kNu);
      finite.add(n.p.data(), kNdx);
    }
    return finite.finite() && min_pivot > 1e-8 * max_diag;
  }

  /// The Riccati step from dx0 (after riccati()): du_k = F_k dx_k + f_k, dx_k+1 = A_k dx_k +
  /// B_k du_k + d_k. It is the condensed QP's solution when it satisfies every bound and row
  /// (riccatiSolve()).
  void riccatiStep(const Tangent& dx0, VectorX& du, std::vector<Tangent>& dx) const noexcept {
    dx[0] = dx0;
    for (int k = 0; k < kN; ++k) {
      const Node& n = nodes_[k];
      Vec<kNz> z;
      z.template head<kNdx>() = dx[k];
      z.template tail<kNu>() = n.f;
      detail::gemvT(kNu, kNdx, n.Ft.data(), kNdx, dx[k].data(), z.data() + kNdx);
      du.template segment<kNu>(k * kNu) = z.template tail<kNu>();
      dx[k + 1] = n.d;
      detail::gemvT(kNdx, kNz, n.AB.data(), kNz, z.data(), dx[k + 1].data());
    }
  }

  /// After riccati(): prepares the Riccati step on a working set, the QP's (ws: one code per
  /// bound, then per row of A: kWsLower, kWsUpper, kWsEquality, or 0 for an inactive one). With
  /// those bounds and rows held as equalities, and nu their multipliers as a linear term C_W'nu
  /// of the objective, the minimiser is the Riccati step z0 (riccatiStep()) plus D nu, D =
  /// -H^-1 C_W'; C_W z = b_W then gives M nu = C_W z0 - b_W with M = C_W H^-1 C_W' = -C_W D
  /// (m x m, positive definite when the entries are independent). Here: D in the sparse
  /// variables (per node zw_: for each entry, a backward sweep of the recursion's vector part
  /// from the entry's unit term and a roll-out from dx_0 = 0 without gaps, all entries at once),
  /// M and its Cholesky factor. Returns why not (RiccatiDecline::None: it did), for the condensed
  /// QP to take the step: MaxRows with more than kRiccatiRows entries, NodeZeroRow with a row of
  /// node 0 without inputs (condense() drops it), Dependent when a pivot of M's Cholesky is at
  /// most 1e-9 of its diagonal entry (entries nearly dependent). active: ws's number of entries
  /// (0: nothing to read).
  template <class WS>
  RiccatiDecline riccatiWorkingSet(const WS& ws, int active) noexcept {
    clearWs();
    if (active == 0) return RiccatiDecline::None;
    for (int c = 0; c < kNv + kNg; ++c) {
      const int code = ws(c);
      if (code == 0) continue;
      if (m_ == kRiccatiRows) return declineWs(RiccatiDecline::MaxRows);
      const WsEntry e = entryOf(c, code);
      if constexpr (kNc > 0)
        if (e.kind == WsEntry::kStage && e.node == 0 &&
            !(nodes_[0].Cu.row(e.row).norm() > kDropTol))
          return declineWs(RiccatiDecline::NodeZeroRow);
      ws_[m_++] = e;
      in_ws_[c] = 1;
    }
    if (m_ == 0) return RiccatiDecline::None;
    sweep(0);
    for (int i = 0; i < m_; ++i) schurColumn(i);
    return factorSchur() ? RiccatiDecline::None : declineWs(RiccatiDecline::Dependent);
  }

  /// Entries of the working set the Riccati step holds (0 after riccatiWorkingSet() declined).
  int riccatiRows() const noexcept { return m_; }
  /// Entry j's index in the QP (bounds, then kNv + row of A), j < riccatiRows().
  int riccatiEntry(int j) const noexcept { return ws_[j].index; }

  /// The Riccati step from dx0 on the working set of riccatiWorkingSet(), into du and dx, with
  /// its multipliers in the QP's convention (H du + h = sum of y_i a_i over the active bounds and
  /// rows, y >= 0 at a lower side, y <= 0 at an upper one; problem units, unscaled) in yb (kNv)
  /// and yc (kNg), zero for the others. Returns true when the step satisfies the condensed QP's
  /// KKT conditions: stationarity and complementarity by construction, every other bound and
  /// row checked without tolerance (primal feasibility), every multiplier's sign checked
  /// (dual feasibility). Otherwise it changes the working set, as a primal-dual active-set step
  /// would: it drops the entry whose multiplier is the most wrong, or else adds the most
  /// violated bound or row (violation over its row's norm), recomputes that entry's responses
  /// (one sweep) and M's factor, and tries again, at most max_changes times (changes: how many
  /// it made), never holding more than max_rows entries. false: the condensed QP takes the step
  /// (the working set held here may then be another than the QP's; riccatiWorkingSet() reads the
  /// QP's again).
  bool riccatiSolve(const Tangent& dx0, const VectorX& lbu, const VectorX& ubu, VectorX& du,
                    std::vector<Tangent>& dx, VectorX& yb, VectorX& yc, int max_rows,
                    int max_changes, int& changes) noexcept {
    changes = 0;
    riccatiStep(dx0, du, dx);
    if (m_ > 0) {
      du0_ = du;
      dx0_ = dx;
    }
    for (;;) {
      double nu[kRiccatiRows];
      const int wrong = multipliers(lbu, ubu, nu);
      if (wrong == -2) return false;  // not finite
      if (wrong >= 0) {
        if (changes == max_changes) return false;
        ++changes;
        dropEntry(wrong);
        if (m_ == 0) {
          du = du0_;
          dx = dx0_;
        }
        if (!factorSchur()) return clearWs();
        continue;
      }
      if (m_ > 0) {  // z = z0 + D nu
        du = du0_;
        dx = dx0_;
        for (int k = 0; k <= kN; ++k) {
          const double* zw = zw_[k].data();
          detail::gemvT(kNdx, m_, zw, kRiccatiRows, nu, dx[k].data());
          if (k < kN)
            detail::gemvT(kNu, m_, zw + kNdx * kRiccatiRows, kRiccatiRows, nu, du.data() + k * kNu);
        }
      }
      WsEntry add;
      const int viol = mostViolated(du, dx, lbu, ubu, add);
      if (viol == 0) {
        yb.setZero();
        yc.setZero();
        for (int j = 0; j < m_; ++j) {
          if (ws_[j].index < kNv)
            yb(ws_[j].index) = -nu[j];
          else
            yc(ws_[j].index - kNv) = -nu[j];
        }
        return true;
      }
      if (viol < 0 || changes == max_changes || m_ >= std::min(max_rows, kRiccatiRows))
        return false;
      ++changes;
      if (m_ == 0) {
        du0_ = du;
        dx0_ = dx;
      }
      ws_[m_++] = add;
      in_ws_[add.index] = 1;
      sweep(m_ - 1);
      schurColumn(m_ - 1);
      if (!factorSchur()) return clearWs();
    }
  }

  /// The working set the Riccati step holds, as the QP's codes (bounds, then rows of A).
  template <class WS>
  void riccatiWorkingSetCodes(WS& ws) const noexcept {
    ws.setZero();
    for (int j = 0; j < m_; ++j) ws(ws_[j].index) = ws_[j].code;
  }

  const Node& node(int k) const noexcept { return nodes_[k]; }
  const Mat<kNcN, kNdx>& terminalCx() const noexcept { return CxN_; }
  const Vec<kNcN>& terminalC() const noexcept { return cN_; }
  const Vec<kNcN>& terminalLo() const noexcept { return loN_; }
  const Vec<kNcN>& terminalHi() const noexcept { return hiN_; }
  int droppedRows() const noexcept { return dropped_; }

 private:
  // The problem's unit residual rows (stageUnitRows, terminalUnitRows) when it declares them.
  template <class P>
  static auto declaredUnitRows(const P& p, int* stage, int* terminal, int) noexcept
      -> decltype(p.stageUnitRows(stage), p.terminalUnitRows(terminal), bool()) {
    p.stageUnitRows(stage);
    p.terminalUnitRows(terminal);
    return true;
  }
  template <class P>
  static bool declaredUnitRows(const P&, int*, int*, long) noexcept {
    return false;
  }

  // The model's kIntegratedInputs (core/integrator.hpp), 0 when it declares none.
  template <class M>
  static constexpr auto integratedInputs(int) noexcept -> decltype(int(M::kIntegratedInputs)) {
    return M::kIntegratedInputs;
  }
  template <class M>
  static constexpr int integratedInputs(long) noexcept {
    return 0;
  }
  static constexpr int kIntegrated = integratedInputs<typename Problem::Model>(0);
  static_assert(kIntegrated >= 0 && kIntegrated <= kNu && kIntegrated <= kNdx,
                "Model::kIntegratedInputs must be in [0, min(kNdx, kNu)]");
  static constexpr int kDenseRows = kNdx - kIntegrated;  // rows of [A B] the GEMMs run over
  // A(i, i) and B(i, i - kNdx + kNu) of the integrated rows i (kIntegrated > 0).
  static Vec<kIntegrated> integratedA(const Node& n) noexcept {
    Vec<kIntegrated> a;
    for (int i = 0; i < kIntegrated; ++i) a(i) = n.AB(kDenseRows + i, kDenseRows + i);
    return a;
  }
  static Vec<kIntegrated> integratedB(const Node& n) noexcept {
    Vec<kIntegrated> b;
    for (int i = 0; i < kIntegrated; ++i) b(i) = n.AB(kDenseRows + i, kDenseRows + kNu + i);
    return b;
  }

  // K = Z + [A B]' P [A B] for node n's [A B] and P = P_k+1 or W_k+1 (kNdx x kNdx, leading
  // dimension kNz, symmetric): all of K (full), or only its blocks Qh (top left) and [St; Rh]
  // (its last nu columns). With ABt = [A B]' as stored: X' = ABt P (X = P [A B]), then K = Z + X'
  // [A B], each entry K(c, a) = Z(c, a) + X(:, c)'[A B](:, a) (K is symmetric: this is the entry
  // a GEMM of [A B]'X puts at (a, c)). The last kIntegrated rows of [A B] (the states that
  // integrate inputs, such as the GTMR's thrusts) have two entries each, A(i, i) and B(i, i -
  // kNdx + kNu): both GEMMs run over the other rows only, and those rows add packets of X' (its
  // rows i, contiguous in each column) and columns i and i + kNu of K (the GTMR's recursion: 25 %
  // fewer FMAs).
  static void costToGo(Node& n, const double* P, bool full) noexcept {
    constexpr int kDense = kDenseRows;
    Mat<kNz, kNdx> Xt;  // ABt P
    double* K = n.K.data();
    const Vec<kIntegrated> a = integratedA(n), b = integratedB(n);
    detail::gemmNN(kNz, kNdx, kDense, n.AB.data(), kNz, P, kNz, Xt.data(), kNz, false);
    if constexpr (kIntegrated > 0) {
      for (int c = 0; c < kNdx; ++c) {
        const Eigen::Map<const Vec<kIntegrated>> p(P + c * kNz + kDense);
        Xt.col(c).template segment<kIntegrated>(kDense) += a.cwiseProduct(p);
        Xt.col(c).template segment<kIntegrated>(kDense + kNu) += b.cwiseProduct(p);
      }
    }
    if (full) {
      detail::gemmNTAdd(kNz, kNz, kDense, Xt.data(), kNz, n.AB.data(), kNz, n.Z.data(), K, kNz);
    } else {
      detail::gemmNTAdd(kNdx, kNdx, kDense, Xt.data(), kNz, n.AB.data(), kNz, n.Z.data(), K, kNz);
      detail::gemmNTAdd(kNz, kNu, kDense, Xt.data(), kNz, n.AB.data() + kNdx, kNz,
                        n.Z.data() + kNdx * kNz, K + kNdx * kNz, kNz);
    }
    for (int j = 0; j < kIntegrated; ++j) {
      const int i = kDense + j;
      if (full)
        n.K.col(i) += a(j) * Xt.col(i);
      else
        n.K.col(i).template head<kNdx>() += a(j) * Xt.col(i).template head<kNdx>();
      n.K.col(i + kNu) += b(j) * Xt.col(i);
    }
  }

  // One bound or row of riccatiWorkingSet()'s working set.
  struct WsEntry {
    enum Kind { kBound, kStage, kTerminal };
    Kind kind = kBound;
    int node = 0;   // its node (kN: terminal)
    int row = 0;    // the input (bound) or the row of its node's rows
    int index = 0;  // in the QP: j for bound j, kNv + g for row g of A
    int code = 0;   // kWsLower, kWsUpper or kWsEquality
  };

  // a'(dx_k, du_k) for the entry's row a, dx_k and du_k read with strides sx, su (du_k: null at
  // the terminal node).
  double entryValue(const WsEntry& e, const double* dx_k, int sx, const double* du_k,
                    int su) const noexcept {
    if (e.kind == WsEntry::kBound) return du_k[e.row * su];
    double v = 0.0;
    if (e.kind == WsEntry::kStage) {
      if constexpr (kNc > 0) {
        const Node& n = nodes_[e.node];
        for (int i = 0; i < kNdx; ++i) v += n.Cx(e.row, i) * dx_k[i * sx];
        for (int i = 0; i < kNu; ++i) v += n.Cu(e.row, i) * du_k[i * su];
      }
    } else if constexpr (kNcN > 0) {
      for (int i = 0; i < kNdx; ++i) v += CxN_(e.row, i) * dx_k[i * sx];
    }
    return v;
  }

  WsEntry entryOf(int c, int code) const noexcept {
    WsEntry e;
    e.index = c;
    e.code = code;
    if (c < kNv) {
      e.kind = WsEntry::kBound;
      e.node = c / kNu;
      e.row = c % kNu;
    } else if (c - kNv < kN * kNc) {
      e.kind = WsEntry::kStage;
      e.node = (c - kNv) / (kNc > 0 ? kNc : 1);
      e.row = (c - kNv) % (kNc > 0 ? kNc : 1);
    } else {
      e.kind = WsEntry::kTerminal;
      e.node = kN;
      e.row = c - kNv - kN * kNc;
    }
    return e;
  }

  // The responses D of the working set's columns j0 .. m_ - 1 (riccatiWorkingSet()). Backward:
  // s = each column's cost-to-go gradient at dx_k+1 (zero past its entry's node), y = [A B]'s +
  // the entry's [cx; cu] at its node, Fw = -Rh^-1 y_u, s_k = y_x + F'y_u. Forward from dx_0 = 0,
  // on the transposes (one row per entry): du_k' = dx_k'F_k' + Fw_k', dx_k+1' = [dx_k' du_k']
  // [A B]', two GEMMs per node with [A B]' and F_k' as stored.
  void sweep(int j0) noexcept {
    const int cols = m_ - j0;
    int last = 0;
    for (int j = j0; j < m_; ++j) last = std::max(last, ws_[j].node);
    Mat<kNdx, kRiccatiRows> s;
    s.leftCols(cols).setZero();
    if constexpr (kNcN > 0)
      for (int j = j0; j < m_; ++j)
        if (ws_[j].kind == WsEntry::kTerminal) s.col(j - j0) = CxN_.row(ws_[j].row).transpose();
    for (int k = kN - 1; k > last; --k) fw_[k].middleRows(j0, cols).setZero();
    for (int k = std::min(last, kN - 1); k >= 0; --k) {
      Node& n = nodes_[k];
      Mat<kNz, kRiccatiRows> y;
      if (k < last) {  // y = ABt s, over the rows of [A B] that are not integrated inputs
        detail::gemmNN(kNz, cols, kDenseRows, n.AB.data(), kNz, s.data(), kNdx, y.data(), kNz,
                       false);
        if constexpr (kIntegrated > 0) {
          const Vec<kIntegrated> a = integratedA(n), b = integratedB(n);
          for (int j = 0; j < cols; ++j) {
            const Vec<kIntegrated> sj = s.col(j).template tail<kIntegrated>();
            y.col(j).template segment<kIntegrated>(kDenseRows) += a.cwiseProduct(sj);
            y.col(j).template segment<kIntegrated>(kDenseRows + kNu) += b.cwiseProduct(sj);
          }
        }
      } else
        y.leftCols(cols).setZero();
      for (int j = j0; j < m_; ++j) {
        const WsEntry& e = ws_[j];
        if (e.node != k) continue;
        if (e.kind == WsEntry::kBound) {
          y(kNdx + e.row, j - j0) += 1.0;
        } else if constexpr (kNc > 0) {
          y.col(j - j0).template head<kNdx>() += n.Cx.row(e.row).transpose();
          y.col(j - j0).template tail<kNu>() += n.Cu.row(e.row).transpose();
        }
      }
      for (int j = 0; j < cols; ++j) {  // Fw = -(L L')^-1 y_u (L's diagonal stored inverted)
        double w[kNu];
        for (int a = 0; a < kNu; ++a) {
          double v = y(kNdx + a, j);
          for (int b = 0; b < a; ++b) v -= n.L(a, b) * w[b];
          w[a] = v * n.L(a, a);
        }
        for (int a = kNu - 1; a >= 0; --a) {
          double v = w[a];
          for (int b = a + 1; b < kNu; ++b) v -= n.L(b, a) * w[b];
          w[a] = v * n.L(a, a);
          fw_[k](j0 + j, a) = -w[a];
        }
      }
      s.leftCols(cols) = y.template topRows<kNdx>().leftCols(cols);
      detail::gemmNN(kNdx, cols, kNu, n.Ft.data(), kNdx, y.data() + kNdx, kNz, s.data(), kNdx,
                     true);
    }
    constexpr int R = kRiccatiRows;
    zw_[0].block(j0, 0, cols, kNdx).setZero();
    for (int k = 0; k < kN; ++k) {
      const Node& n = nodes_[k];
      double* z = zw_[k].data() + j0;
      zw_[k].block(j0, kNdx, cols, kNu) = fw_[k].middleRows(j0, cols);
      detail::gemmNN(cols, kNu, kNdx, z, R, n.Ft.data(), kNdx, z + kNdx * R, R, true);
      double* zn = zw_[k + 1].data() + j0;  // dx_k+1' = z ABt, the integrated columns by hand
      detail::gemmNN(cols, kDenseRows, kNz, z, R, n.AB.data(), kNz, zn, R, false);
      const Vec<kIntegrated> a = integratedA(n), b = integratedB(n);
      for (int l = 0; l < kIntegrated; ++l) {
        const int i = kDenseRows + l;
        for (int j = 0; j < cols; ++j)
          zn[i * R + j] = a(l) * z[i * R + j] + b(l) * z[(i + kNu) * R + j];
      }
    }
  }

  // Column c of M = -C_W D (and its row, M symmetric): a_i'D_c at entry i's node.
  void schurColumn(int c) noexcept {
    for (int i = 0; i < m_; ++i) {
      const double* z = zw_[ws_[i].node].data() + c;
      M_(i, c) = M_(c, i) =
          -entryValue(ws_[i], z, kRiccatiRows, z + kNdx * kRiccatiRows, kRiccatiRows);
    }
  }

  // M = Lm Lm'; false when a pivot is at most 1e-9 of its diagonal entry (or not finite).
  bool factorSchur() noexcept {
    for (int j = 0; j < m_; ++j) {
      double d = M_(j, j);
      for (int i = 0; i < j; ++i) d -= Lm_(j, i) * Lm_(j, i);
      if (!(d > 1e-9 * M_(j, j))) return false;
      Lm_(j, j) = std::sqrt(d);
      for (int r = j + 1; r < m_; ++r) {
        double v = M_(r, j);
        for (int i = 0; i < j; ++i) v -= Lm_(r, i) * Lm_(j, i);
        Lm_(r, j) = v / Lm_(j, j);
      }
    }
    return true;
  }

  // Entry j leaves the working set (the last one takes its place).
  void dropEntry(int j) noexcept {
    in_ws_[ws_[j].index] = 0;
    const int last = m_ - 1;
    if (j != last) {
      ws_[j] = ws_[last];
      for (auto& z : zw_) z.row(j) = z.row(last);
      M_.row(j).head(m_) = M_.row(last).head(m_);
      M_.col(j).head(m_) = M_.col(last).head(m_);
      M_(j, j) = M_(last, last);
    }
    --m_;
  }

  // The working set's multipliers nu (M nu = C_W z0 - b_W at the step z0 = (du0_, dx0_), y =
  // -nu). Returns -1 when every y has its sign, else the entry whose y is the most wrong, -2
  // when one is not finite.
  int multipliers(const VectorX& lbu, const VectorX& ubu, double* nu) const noexcept {
    for (int j = 0; j < m_; ++j) {
      const WsEntry& e = ws_[j];
      const double* du_k = e.node < kN ? du0_.data() + e.node * kNu : nullptr;
      double v = entryValue(e, dx0_[e.node].data(), 1, du_k, 1), target = 0.0;
      if (e.kind == WsEntry::kBound) {
        target = e.code == kWsUpper ? ubu(e.index) : lbu(e.index);
      } else if (e.kind == WsEntry::kStage) {
        if constexpr (kNc > 0) {
          const Node& n = nodes_[e.node];
          v += n.c(e.row);
          target = e.code == kWsUpper ? n.hi(e.row) : n.lo(e.row);
        }
      } else if constexpr (kNcN > 0) {
        v += cN_(e.row);
        target = e.code == kWsUpper ? hiN_(e.row) : loN_(e.row);
      }
      nu[j] = v - target;
    }
    for (int j = 0; j < m_; ++j) {
      for (int i = 0; i < j; ++i) nu[j] -= Lm_(j, i) * nu[i];
      nu[j] /= Lm_(j, j);
    }
    for (int j = m_ - 1; j >= 0; --j) {
      for (int i = j + 1; i < m_; ++i) nu[j] -= Lm_(i, j) * nu[i];
      nu[j] /= Lm_(j, j);
    }
    int wrong = -1;
    double worst = 0.0;
    for (int j = 0; j < m_; ++j) {
      if (!std::isfinite(nu[j])) return -2;
      const double y = -nu[j];
      const int code = ws_[j].code;
      const double bad = code == kWsLower ? -y : code == kWsUpper ? y : 0.0;
      if (bad > worst) {
        worst = bad;
        wrong = j;
      }
    }
    return wrong;
  }

  // The bound or row that (dx, du) violates the most (violation over the row's norm), not
  // counting the working set's (equalities by construction), without tolerance. Node 0's rows
  // without inputs (|Cu_0 row| <= kDropTol) are fixed by dx0 and skipped, as condense() drops
  // them; other rows out of the inputs' reach are checked (the QP drops them: a violated one only
  // costs the fallback). Returns 0 when none is violated, 1 with the entry in e, -1 for NaN.
  int mostViolated(const VectorX& du, const std::vector<Tangent>& dx, const VectorX& lbu,
                   const VectorX& ubu, WsEntry& e) const noexcept {
    double worst = 0.0;
    int found = 0;
    const auto consider = [&](int index, double v, double lo, double hi, double norm) {
      if (v >= lo && v <= hi) return;
      if (!(v == v)) {
        found = -1;
        return;
      }
      if (in_ws_[index]) return;
      const double bad = (v > hi ? v - hi : lo - v) / norm;
      if (found >= 0 && bad > worst) {
        worst = bad;
        found = 1;
        e = entryOf(index, lo == hi ? kWsEquality : v > hi ? kWsUpper : kWsLower);
      }
    };
    for (int j = 0; j < kNv; ++j) consider(j, du(j), lbu(j), ubu(j), 1.0);
    if constexpr (kNc > 0) {
      for (int k = 0; k < kN; ++k) {
        const Node& n = nodes_[k];
        Vec<kNc> v = n.c;
        detail::gemvN(kNc, kNdx, n.Cx.data(), kNc, dx[k].data(), v.data());
        detail::gemvN(kNc, kNu, n.Cu.data(), kNc, du.data() + k * kNu, v.data());
        for (int i = 0; i < kNc; ++i) {
          if (v(i) >= n.lo(i) && v(i) <= n.hi(i)) continue;
          const double cu = n.Cu.row(i).norm();
          if (k == 0 && !(cu > kDropTol)) continue;
          consider(kNv + k * kNc + i, v(i), n.lo(i), n.hi(i),
                   std::sqrt(n.Cx.row(i).squaredNorm() + cu * cu));
        }
      }
    }
    if constexpr (kNcN > 0) {
      Vec<kNcN> v = cN_;
      detail::gemvN(kNcN, kNdx, CxN_.data(), kNcN, dx[kN].data(), v.data());
      for (int i = 0; i < kNcN; ++i)
        if (!(v(i) >= loN_(i) && v(i) <= hiN_(i)))
          consider(kNv + kN * kNc + i, v(i), loN_(i), hiN_(i), CxN_.row(i).norm());
    }
    return found;
  }

  bool clearWs() noexcept {
    for (int j = 0; j < m_; ++j) in_ws_[ws_[j].index] = 0;
    m_ = 0;
    return false;
  }
  RiccatiDecline declineWs(RiccatiDecline why) noexcept {
    clearWs();
    return why;
  }

  // Columns of row g that can be nonzero: the inputs of the nodes up to the row's own.
  static constexpr int reach(int g) noexcept {
    return g < kN * kNc ? (g / (kNc > 0 ? kNc : 1) + 1) * kNu : kNv;
  }

  // C (m x cols, ldc) = Tt B' for Tt (m x kNdx, leading dimension kNv) and B (cols x kNdx): Cx_k
  // as stored (ldb: its leading dimension), or, with Transposed, A_k given by A_k' (kNdx x cols,
  // ldb: the rows of [A B]'), so that no transpose is formed. The structure of B's rows comes
  // from detail::rowStructure(T) (single_, reach_): a row with one nonzero v, in column c, gives v
  // times column c of Tt (a copy for the unit rows: the GTMR's thrust rows and the thrust rows of
  // A; a scaled copy for the seed configuration's gamma-dependent rate rows, one entry each);
  // each run of other rows is one GEMM over the leading columns of B its entries reach. The
  // values are those of the GEMM (up to the sign of a zero).
  template <bool Transposed>
  void productByColumns(int m, const double* tt, const double* B, int ldb, int cols, double* C,
                        int ldc) const noexcept {
    int j = 0;
    while (j < cols) {
      if (single_[j] >= 0) {
        const double* src = tt + long(single_[j]) * kNv;
        const double v = Transposed ? B[single_[j] + long(j) * ldb] : B[j + long(single_[j]) * ldb];
        double* dst = C + long(j) * ldc;
        if (v == 1.0) {
          for (int i = 0; i < m; ++i) dst[i] = src[i];
        } else {
          for (int i = 0; i < m; ++i) dst[i] = v * src[i];
        }
        ++j;
        continue;
      }
      int end = j, depth = 0;
      for (; end < cols && single_[end] < 0; ++end) depth = std::max(depth, reach_[end]);
      if (Transposed)
        detail::gemmNN(m, end - j, depth, tt, kNv, B + long(j) * ldb, ldb, C + long(j) * ldc, ldc,
                       false);
      else
        detail::gemmNT(m, end - j, depth, tt, kNv, B + j, ldb, C + long(j) * ldc, ldc, false);
      j = end;
    }
  }

  // Returns false when a row has a non-finite entry (its norm is then not finite; a finite
  // row whose norm overflows counts as non-finite too: nothing sensible can be done with it).
  bool scaleRows() noexcept {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    dropped_ = 0;
    bool finite = true;
    // The squared norms first, then all square roots on packets, then the rows. A row is read
    // and scaled in fixed blocks of 8 up to its reach, rounded up within the row (the entries
    // past the reach are zero): Eigen's expressions on a dynamic-length row spent more on their
    // alignment peeling and remainders than on the row (the seed's 124 rows: 2,120 -> 1,470 TSC
    // cycles, the norms alone 1,140 -> 410).
    using Block8 = Eigen::Array<double, 8, 1>;
    for (int i = 0; i < kNg; ++i) {
      const double* row = A.data() + long(i) * kNv;
      const int len = reach(i);
      Block8 acc = Block8::Zero();
      int j = 0;
      for (; j + 8 <= kNv && j < len; j += 8) acc += Eigen::Map<const Block8>(row + j).square();
      double s = acc.sum();
      for (; j < len; ++j) s += row[j] * row[j];
      row_norm_(i) = s;
    }
    row_norm_ = row_norm_.sqrt();
    for (int i = 0; i < kNg; ++i) {
      const int len = reach(i);
      auto a = A.row(i).head(len);
      const double nrm = row_norm_(i);
      if (!std::isfinite(nrm)) {
        finite = false;
        continue;
      }
      if (!(nrm > kDropTol)) {
        a.setZero();
        lbA0(i) = -kInf;
        ubA0(i) = kInf;
        row_scale(i) = 0.0;
        row_dropped(i) = 1;
        row_length(i) = 0;
        ++dropped_;
        continue;
      }
      const double s = 1.0 / nrm;
      double* row = A.data() + long(i) * kNv;
      int c = 0;
      for (; c + 8 <= kNv && c < len; c += 8) Eigen::Map<Block8>(row + c) *= s;
      for (; c < len; ++c) row[c] *= s;
      lbA0(i) *= s;
      ubA0(i) *= s;
      row_scale(i) = s;
      row_dropped(i) = 0;
      // Its length, by blocks of kNu from its reach: a stage row without inputs of its own node
      // (Cu_k = 0: the FoV rows) ends a block earlier.
      int l = len;
      for (; l > kNu; l -= kNu) {
        bool zero = true;
        for (int j = l - kNu; j < l; ++j) zero = zero && row[j] == 0.0;
        if (!zero) break;
      }
      row_length(i) = l;
    }
    return finite;
  }

  std::vector<Node> nodes_;
  // Responses of the Riccati step to the multipliers of the working set (riccatiWorkingSet()),
  // per node, one row per active bound or row (so that the roll-out is one GEMM for all of
  // them): [dx_k' du_k'] and the feedforward that gives du_k. Apart from the nodes, whose
  // stride they would more than double (the seed's plain Riccati steps took 1.07x as long).
  std::vector<Mat<kRiccatiRows, kNz>> zw_;
  std::vector<Mat<kRiccatiRows, kNu>> fw_;

 public:
  // Condensed data (Dynamic storage sized once; see the header comment for their meaning).
  MatrixX H;
  VectorX h0;
  RowMatrixX A;
  VectorX lbA0, ubA0, row_scale;
  Eigen::VectorXi row_dropped;
  /// Row i of A is zero beyond its first row_length(i) entries (0: a dropped row), for
  /// qp::ActiveSetQp::declareRows().
  Eigen::VectorXi row_length;
  VectorX lb, ub;  ///< absolute input bounds; subtract ubar for the QP

 private:
  static constexpr int kNcMax = kNc > kNcN ? kNc : kNcN;
  static constexpr int kNs = kNdx > kNcMax ? kNdx : kNcMax;
  MatrixX tt_[2];                          ///< T' of the forward sweep (kNv x kNdx), ping-pong
  int reach_[kNs], single_[kNs];           ///< detail::rowStructure of the current operand
  Eigen::Array<double, kNg, 1> row_norm_;  ///< scaleRows' norms of A's rows
  Mat<kNcN, kNdx> CxN_ = Mat<kNcN, kNdx>::Zero();
  Vec<kNcN> cN_ = Vec<kNcN>::Zero(), loN_ = Vec<kNcN>::Zero(), hiN_ = Vec<kNcN>::Zero();
  int dropped_ = 0;
  // riccatiWorkingSet(): its entries, M's Cholesky factor (lower) and which QP entries it holds.
  WsEntry ws_[kRiccatiRows];
  int m_ = 0;
  Mat<kRiccatiRows, kRiccatiRows> M_ = Mat<kRiccatiRows, kRiccatiRows>::Zero();
  Mat<kRiccatiRows, kRiccatiRows> Lm_ = Mat<kRiccatiRows, kRiccatiRows>::Zero();
  VectorX du0_;  // riccatiSolve(): the Riccati step without the working set
  std::vector<Tangent> dx0_;
  std::array<unsigned char, kNv + kNg> in_ws_;
};

}  // namespace pnmpc
