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
// and the forward sweep Gamma_k = [Phi_k0 G_k0 .. G_k,k-1], Gamma_k+1 = [A_k Gamma_k, B_k], so
// each block row of H, Hx0 and A is one GEMM with Gamma_k. The vector h0 follows from the adjoint
// mu_N = Q_N e_N + q_N, mu_k = Q_k e_k + q_k + A_k'mu_k+1, h0_k = r_k + S_k e_k + B_k'mu_k+1.
// The feedback phase (embed()) is then two matrix-vector products; expand() recovers dx.
//
// General rows are scaled to unit Euclidean norm (row_scale), so A, lbA0, ubA0 and Cx0 are in
// scaled units; multiply QP row duals by row_scale to return to the problem's units. A row with
// no input dependence (|row| below kDropTol: rows of c_0 not touching u_0, and any other row
// unreachable by the inputs) is fixed by x0: it is dropped (zero row, infinite bounds).
//
// Invariant: all storage is sized in the constructor; linearize(), condense(), embed() and
// expand() allocate nothing and are noexcept.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <vector>

#include "pnmpc/core/integrator.hpp"
#include "pnmpc/core/ocp.hpp"

namespace pnmpc {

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
  using MatrixX = Eigen::MatrixXd;
  using RowMatrixX = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using VectorX = Eigen::VectorXd;

  /// Per-node linearisation (tangent space).
  struct Node {
    Mat<kNdx, kNdx> A, Q, W;
    Mat<kNdx, kNu> B;
    Mat<kNu, kNdx> S, M;
    Mat<kNu, kNu> R;
    Vec<kNdx> d, q, e, mu;
    Vec<kNu> r, ulo, uhi;
    Mat<kNc, kNdx> Cx;
    Mat<kNc, kNu> Cu;
    Vec<kNc> c, lo, hi;
  };

  Condensing()
      : nodes_(kN + 1),
        H(kNv, kNv),
        Hx0(kNv, kNdx),
        h0(kNv),
        A(kNg, kNv),
        Cx0(kNg, kNdx),
        lbA0(kNg),
        ubA0(kNg),
        row_scale(kNg),
        row_dropped(kNg),
        lb(kNv),
        ub(kNv),
        gamma_{MatrixX::Zero(kNdx, kNdx + kNv), MatrixX::Zero(kNdx, kNdx + kNv)} {
    H.setZero();
    Hx0.setZero();
    h0.setZero();
    A.setZero();
    Cx0.setZero();
    lbA0.setZero();
    ubA0.setZero();
    row_scale.setOnes();
    row_dropped.setZero();
    lb.setZero();
    ub.setZero();
    for (Node& n : nodes_) {
      n.A.setZero();
      n.B.setZero();
      n.Q.setZero();
      n.W.setZero();
      n.S.setZero();
      n.M.setZero();
      n.R.setZero();
      n.d.setZero();
      n.q.setZero();
      n.e.setZero();
      n.mu.setZero();
      n.r.setZero();
      n.ulo.setZero();
      n.uhi.setZero();
      n.Cx.setZero();
      n.Cu.setZero();
      n.c.setZero();
      n.lo.setZero();
      n.hi.setZero();
    }
  }

  /// Linearises every node at (xs, us) with parameters ps: RK4 sensitivities and gaps, the
  /// Gauss-Newton cost terms (with `regularisation` added to R), constraints and input bounds.
  /// Returns the cost of the trajectory, NaN when something is not finite.
  double linearize(const Problem& problem, const Rk4<typename Problem::Model>& rk4,
                   const std::vector<State>& xs, const std::vector<Input>& us,
                   const std::vector<Param>& ps, double regularisation) noexcept {
    const auto& model = problem.model();
    double cost = 0.0;
    bool finite = true;
    for (int k = 0; k < kN; ++k) {
      Node& n = nodes_[k];
      State xn;
      rk4.integrate(xs[k], us[k], xn, n.A, n.B);
      model.difference(xn, xs[k + 1], n.d);
      Vec<kNr> r, w;
      Mat<kNr, kNdx> Jx;
      Mat<kNr, kNu> Ju;
      problem.stageResidual(k, xs[k], us[k], ps[k], r, Jx, Ju);
      problem.stageWeights(k, w);
      Mat<kNr, kNdx> WJx = w.asDiagonal() * Jx;
      Mat<kNr, kNu> WJu = w.asDiagonal() * Ju;
      n.Q.noalias() = Jx.transpose() * WJx;
      n.S.noalias() = Ju.transpose() * WJx;
      n.R.noalias() = Ju.transpose() * WJu;
      n.R.diagonal().array() += regularisation;
      n.q.noalias() = WJx.transpose() * r;
      n.r.noalias() = WJu.transpose() * r;
      cost += 0.5 * r.dot(w.asDiagonal() * r);
      problem.stageConstraints(k, xs[k], us[k], ps[k], n.c, n.lo, n.hi, n.Cx, n.Cu);
      problem.inputBounds(k, n.ulo, n.uhi);
      finite = finite && n.A.allFinite() && n.B.allFinite() && n.d.allFinite() && n.Q.allFinite() &&
               n.S.allFinite() && n.R.allFinite() && n.q.allFinite() && n.r.allFinite() &&
               n.c.allFinite() && n.Cx.allFinite() && n.Cu.allFinite();
    }
    Node& t = nodes_[kN];
    Vec<kNrN> r, w;
    Mat<kNrN, kNdx> Jx;
    problem.terminalResidual(xs[kN], ps[kN], r, Jx);
    problem.terminalWeights(w);
    Mat<kNrN, kNdx> WJx = w.asDiagonal() * Jx;
    t.Q.noalias() = Jx.transpose() * WJx;
    t.q.noalias() = WJx.transpose() * r;
    cost += 0.5 * r.dot(w.asDiagonal() * r);
    problem.terminalConstraints(xs[kN], ps[kN], cN_, loN_, hiN_, CxN_);
    finite = finite && t.Q.allFinite() && t.q.allFinite() && cN_.allFinite() && CxN_.allFinite();
    return finite ? cost : std::numeric_limits<double>::quiet_NaN();
  }

  /// Matrix phase and the dx0-independent vectors: H (full, symmetric), Hx0, h0, A, Cx0,
  /// lbA0, ubA0, lb, ub, row_scale, row_dropped. Returns false when the result is not finite.
  bool condense() noexcept {
    // Backward: W, M, and the diagonal blocks of H.
    nodes_[kN].W = nodes_[kN].Q;
    for (int k = kN - 1; k >= 0; --k) {
      Node& n = nodes_[k];
      const Mat<kNdx, kNdx>& Wn = nodes_[k + 1].W;
      Mat<kNdx, kNdx> WA;
      WA.noalias() = Wn * n.A;
      Mat<kNdx, kNu> WB;
      WB.noalias() = Wn * n.B;
      n.M = n.S;
      n.M.noalias() += n.B.transpose() * WA;
      H.template block<kNu, kNu>(k * kNu, k * kNu) = n.R;
      H.template block<kNu, kNu>(k * kNu, k * kNu).noalias() += n.B.transpose() * WB;
      if (k > 0) {
        n.W = n.Q;
        n.W.noalias() += n.A.transpose() * WA;
      }
    }
    // Forward: Gamma_k, block rows of H, Hx0, A and the free response e_k.
    MatrixX* g = &gamma_[0];
    MatrixX* gn = &gamma_[1];
    g->leftCols(kNdx).setIdentity();
    nodes_[0].e.setZero();
    for (int k = 0; k <= kN; ++k) {
      Node& n = nodes_[k];
      const int nc = k * kNu;  // input columns reached by node k
      if (k < kN) {
        Hx0.template middleRows<kNu>(k * kNu).noalias() = n.M * g->leftCols(kNdx);
        if (nc > 0) H.block(k * kNu, 0, kNu, nc).noalias() = n.M * g->middleCols(kNdx, nc);
        if (kNc > 0) {
          const int row = k * kNc;
          if (nc > 0) A.block(row, 0, kNc, nc).noalias() = n.Cx * g->middleCols(kNdx, nc);
          A.block(row, nc, kNc, kNu) = n.Cu;
          Cx0.block(row, 0, kNc, kNdx).noalias() = -n.Cx * g->leftCols(kNdx);
          for (int i = 0; i < kNc; ++i) {
            const double ce = n.c(i) + n.Cx.row(i).dot(n.e);
            lbA0(row + i) = n.lo(i) - ce;
            ubA0(row + i) = n.hi(i) - ce;
          }
        }
        gn->leftCols(kNdx + nc).noalias() = n.A * g->leftCols(kNdx + nc);
        gn->middleCols(kNdx + nc, kNu) = n.B;
        nodes_[k + 1].e.noalias() = n.A * n.e;
        nodes_[k + 1].e += n.d;
        lb.template segment<kNu>(k * kNu) = n.ulo;
        ub.template segment<kNu>(k * kNu) = n.uhi;
        std::swap(g, gn);
      } else if (kNcN > 0) {
        const int row = kN * kNc;
        A.block(row, 0, kNcN, kNv).noalias() = CxN_ * g->middleCols(kNdx, kNv);
        Cx0.block(row, 0, kNcN, kNdx).noalias() = -CxN_ * g->leftCols(kNdx);
        for (int i = 0; i < kNcN; ++i) {
          const double ce = cN_(i) + CxN_.row(i).dot(n.e);
          lbA0(row + i) = loN_(i) - ce;
          ubA0(row + i) = hiN_(i) - ce;
        }
      }
    }
    H.template triangularView<Eigen::StrictlyUpper>() = H.transpose();
    // Adjoint for h0.
    nodes_[kN].mu.noalias() = nodes_[kN].Q * nodes_[kN].e;
    nodes_[kN].mu += nodes_[kN].q;
    for (int k = kN - 1; k >= 0; --k) {
      Node& n = nodes_[k];
      const Vec<kNdx>& mun = nodes_[k + 1].mu;
      h0.template segment<kNu>(k * kNu) = n.r;
      h0.template segment<kNu>(k * kNu).noalias() += n.S * n.e;
      h0.template segment<kNu>(k * kNu).noalias() += n.B.transpose() * mun;
      n.mu = n.q;
      n.mu.noalias() += n.Q * n.e;
      n.mu.noalias() += n.A.transpose() * mun;
    }
    scaleRows();
    return H.allFinite() && Hx0.allFinite() && h0.allFinite() && A.allFinite() && Cx0.allFinite();
  }

  /// Feedback vectors for the initial deviation dx0 (input bounds use lb, ub as stored).
  template <class DH, class DL, class DU>
  void embed(const Tangent& dx0, Eigen::MatrixBase<DH>& h, Eigen::MatrixBase<DL>& lbA,
             Eigen::MatrixBase<DU>& ubA) const noexcept {
    h = h0;
    h.noalias() += Hx0 * dx0;
    if (kNg > 0) {
      tmp_rows_.noalias() = Cx0 * dx0;
      lbA = lbA0 + tmp_rows_;
      ubA = ubA0 + tmp_rows_;
    }
  }

  /// State deviations from dx0 and the input step du: dx_k+1 = A_k dx_k + B_k du_k + d_k.
  template <class D>
  void expand(const Tangent& dx0, const Eigen::MatrixBase<D>& du,
              std::vector<Tangent>& dx) const noexcept {
    dx[0] = dx0;
    for (int k = 0; k < kN; ++k) {
      const Node& n = nodes_[k];
      dx[k + 1] = n.d;
      dx[k + 1].noalias() += n.A * dx[k];
      dx[k + 1].noalias() += n.B * du.template segment<kNu>(k * kNu);
    }
  }

  /// Multipliers of the shooting equations (lambda_0: of x_0 = x0), lambda_N = Q_N dx_N + q_N -
  /// CxN'y_N, lambda_k = Q dx + S'du + q - Cx'y_k + A'lambda_k+1 (y: unscaled row duals).
  template <class DU, class DY>
  void dynamicsMultipliers(const std::vector<Tangent>& dx, const Eigen::MatrixBase<DU>& du,
                           const Eigen::MatrixBase<DY>& y_rows,
                           std::vector<Tangent>& lambda) const noexcept {
    lambda[kN] = nodes_[kN].q;
    lambda[kN].noalias() += nodes_[kN].Q * dx[kN];
    if (kNcN > 0) lambda[kN].noalias() -= CxN_.transpose() * y_rows.segment(kN * kNc, kNcN);
    for (int k = kN - 1; k >= 0; --k) {
      const Node& n = nodes_[k];
      lambda[k] = n.q;
      lambda[k].noalias() += n.Q * dx[k];
      lambda[k].noalias() += n.S.transpose() * du.template segment<kNu>(k * kNu);
      if (kNc > 0) lambda[k].noalias() -= n.Cx.transpose() * y_rows.segment(k * kNc, kNc);
      lambda[k].noalias() += n.A.transpose() * lambda[k + 1];
    }
  }

  const Node& node(int k) const noexcept { return nodes_[k]; }
  const Mat<kNcN, kNdx>& terminalCx() const noexcept { return CxN_; }
  const Vec<kNcN>& terminalC() const noexcept { return cN_; }
  const Vec<kNcN>& terminalLo() const noexcept { return loN_; }
  const Vec<kNcN>& terminalHi() const noexcept { return hiN_; }
  int droppedRows() const noexcept { return dropped_; }

 private:
  void scaleRows() noexcept {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    dropped_ = 0;
    for (int i = 0; i < kNg; ++i) {
      const double nrm = A.row(i).norm();
      if (!(nrm > kDropTol)) {
        A.row(i).setZero();
        Cx0.row(i).setZero();
        lbA0(i) = -kInf;
        ubA0(i) = kInf;
        row_scale(i) = 0.0;
        row_dropped(i) = 1;
        ++dropped_;
        continue;
      }
      const double s = 1.0 / nrm;
      A.row(i) *= s;
      Cx0.row(i) *= s;
      lbA0(i) *= s;
      ubA0(i) *= s;
      row_scale(i) = s;
      row_dropped(i) = 0;
    }
  }

  std::vector<Node> nodes_;

 public:
  // Condensed data (Dynamic storage sized once; see the header comment for their meaning).
  MatrixX H, Hx0;
  VectorX h0;
  RowMatrixX A;
  MatrixX Cx0;
  VectorX lbA0, ubA0, row_scale;
  Eigen::VectorXi row_dropped;
  VectorX lb, ub;  ///< absolute input bounds; subtract ubar for the QP

 private:
  MatrixX gamma_[2];
  mutable VectorX tmp_rows_ = VectorX::Zero(kNg);
  Mat<kNcN, kNdx> CxN_ = Mat<kNcN, kNdx>::Zero();
  Vec<kNcN> cN_ = Vec<kNcN>::Zero(), loN_ = Vec<kNcN>::Zero(), hiN_ = Vec<kNcN>::Zero();
  int dropped_ = 0;
};

}  // namespace pnmpc
