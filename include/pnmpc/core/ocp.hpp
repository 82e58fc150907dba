// The multiple-shooting optimal control problem interface of the generic core.
//
// A Problem describes, over N shooting intervals of length dt,
//
//   min  sum_{k=0}^{N-1} 1/2 |r_k(x_k, u_k, p_k)|^2_{W_k}  +  1/2 |r_N(x_N, p_N)|^2_{W_N}
//   s.t. x_0 = x_hat,   x_{k+1} = Phi(x_k, u_k)            (RK4 of core/integrator.hpp)
//        u_lo_k <= u_k <= u_hi_k                            (simple input bounds)
//        c_lo_k <= c_k(x_k, u_k, p_k) <= c_hi_k, k < N      (two-sided path rows)
//        c_lo_N <= c_N(x_N, p_N) <= c_hi_N                  (terminal rows)
//
// with W diagonal (Gauss-Newton Hessian J' W J) and every Jacobian taken in the model's tangent
// space (dx of size kNdx, x <- x ⊞ dx). A problem type provides:
//
//   using Model = ...;                       // satisfies the interface of core/integrator.hpp
//   static constexpr int kHorizon;           // N
//   static constexpr int kNr, kNrN;          // stage / terminal residual sizes
//   static constexpr int kNc, kNcN;          // stage / terminal constraint rows (may be 0)
//   static constexpr int kNp;                // parameters per node (>= 1; references, features)
//   const Model& model() const noexcept;
//   double dt() const noexcept;  int substeps() const noexcept;
//
//   void stageResidual(int k, const State& x, const Input& u, const Param& p,
//                      Vec<kNr>& r, Mat<kNr, kNdx>& J_r_x, Mat<kNr, kNu>& J_r_u) const noexcept;
//   void terminalResidual(const State& x, const Param& p, Vec<kNrN>& r,
//                         Mat<kNrN, kNdx>& J_r_x) const noexcept;
//   void stageWeights(int k, Vec<kNr>& w) const noexcept;   // diagonal of W_k (>= 0)
//   void terminalWeights(Vec<kNrN>& w) const noexcept;
//   (the types are the aliases of OcpDims<Problem>: Vec, Mat, State, Input, Param)
//   void stageConstraints(int k, const State& x, const Input& u, const Param& p, Vec<kNc>& c,
//                         Vec<kNc>& lo, Vec<kNc>& hi, Mat<kNc, kNdx>& J_c_x,
//                         Mat<kNc, kNu>& J_c_u) const noexcept;   // +-inf: side absent
//   void terminalConstraints(const State& x, const Param& p, Vec<kNcN>& c, Vec<kNcN>& lo,
//                            Vec<kNcN>& hi, Mat<kNcN, kNdx>& J_c_x) const noexcept;
//   void inputBounds(int k, Input& lo, Input& hi) const noexcept;
//   bool stageRowSoftenable(int i) const noexcept;     // row i of c_k may take an L1 slack
//   bool terminalRowSoftenable(int i) const noexcept;
//   optional: the residual rows that are unit rows at every node and point (one entry 1, in the
//   same column, zeros elsewhere): unit[i] = that column of [J_r_x J_r_u] (of J_r_x for the
//   terminal residual), -1 for any other row. The Gauss-Newton product then skips its scan of
//   the rows' structure; a row declared unit that is not is a wrong Hessian, so a problem's
//   tests check its declaration against its Jacobians.
//   void stageUnitRows(int* unit) const noexcept;      // kNr entries
//   void terminalUnitRows(int* unit) const noexcept;   // kNrN entries
//   optional: the residual Jacobians row-major, [J_r_x J_r_u] in one matrix (RowMat of
//   OcpDims), with the values of the column-major members; the Gauss-Newton product then
//   copies the residual rows it multiplies instead of gathering them entry by entry:
//   void stageResidual(int k, const State& x, const Input& u, const Param& p, Vec<kNr>& r,
//                      RowMat<kNr, kNdx + kNu>& J_r) const noexcept;
//   void terminalResidual(const State& x, const Param& p, Vec<kNrN>& r,
//                         RowMat<kNrN, kNdx>& J_r) const noexcept;
//
// The Model also provides x ⊞ dx and x1 ⊟ x0 (static or member functions):
//   void retract(const State& x, const Tangent& dx, State& out) const noexcept;
//   void difference(const State& x1, const State& x0, Tangent& dx) const noexcept;
//
// Rows of c_0 that do not depend on u_0 (J_c_u row zero) are fixed by the measured x_0: the core
// drops them from the QP rather than let an unreachable row make it infeasible.
// All members used in the loop are noexcept and allocation-free; the problem may keep mutable
// per-node data (references, feature positions) as its own members, set between steps.
#pragma once

#include <Eigen/Core>

namespace pnmpc {

/// R x C, row-major (Eigen: a single column stays column-major): the optional row-major residual
/// Jacobians of a problem (above).
template <int R, int C>
using RowMajorMatrix = Eigen::Matrix<double, R, C, (C > 1 ? Eigen::RowMajor : Eigen::ColMajor)>;

/// Compile-time sizes of a Problem, gathered in one place.
template <class Problem>
struct OcpDims {
  using Model = typename Problem::Model;
  static constexpr int kN = Problem::kHorizon;
  static constexpr int kNx = Model::kNx;
  static constexpr int kNdx = Model::kNdx;
  static constexpr int kNu = Model::kNu;
  static constexpr int kNr = Problem::kNr;
  static constexpr int kNrN = Problem::kNrN;
  static constexpr int kNc = Problem::kNc;
  static constexpr int kNcN = Problem::kNcN;
  static constexpr int kNp = Problem::kNp;
  static constexpr int kNv = kN * kNu;         ///< condensed QP variables
  static constexpr int kNg = kN * kNc + kNcN;  ///< condensed general rows (stage, then terminal)
  static_assert(kN >= 1 && kNdx >= 1 && kNu >= 1 && kNr >= 1, "empty OCP");
  static_assert(kNc >= 0 && kNcN >= 0 && kNrN >= 0 && kNp >= 1, "negative OCP size");

  template <int R>
  using Vec = Eigen::Matrix<double, R, 1>;
  template <int R, int C>
  using Mat = Eigen::Matrix<double, R, C>;
  template <int R, int C>
  using RowMat = RowMajorMatrix<R, C>;
  using State = typename Model::State;
  using Input = typename Model::Input;
  using Tangent = Vec<kNdx>;
  using Param = Vec<kNp>;
};

}  // namespace pnmpc
