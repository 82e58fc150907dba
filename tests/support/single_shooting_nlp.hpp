// An Ipopt TNLP of any core Problem (core/ocp.hpp) in single-shooting form: the inputs are the
// variables, the states follow from x0 by the same RK4, so once the SQP's shooting gaps close
// both solvers face the very same discretised NLP (same cost, rows and bounds). Ipopt gets exact
// first derivatives from forward tangent sensitivities S_k = d x_k / d u computed here,
// independently of the core's condensing. Rows of c_0 that do not depend on u_0 are fixed by x0
// and left out, as the core does. Test-only code: it allocates freely.
//
// Hessian (HessianMode): by default the Gauss-Newton Hessian of the objective
// f = sum_k 0.5 r_k' W_k r_k (stages and terminal), obj_factor * sum_k J_k' W_k J_k with
// J_k = d r_k / d u from the same sensitivities, as a dense lower triangle. The residual
// curvature and the constraint curvature (the lambda terms) are deliberately left out: the
// model Hessian only changes the path, not the KKT conditions, so Ipopt converges to the same
// KKT points (linearly rather than quadratically where the residuals or the active rows'
// multipliers are not small), and the core's SQP uses the same Gauss-Newton model. Ipopt's
// limited-memory quasi-Newton Hessian remains selectable (HessianMode::LimitedMemory).
#pragma once

#include <IpIpoptApplication.hpp>
#include <IpIpoptData.hpp>
#include <IpTNLP.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include "pnmpc/core/integrator.hpp"
#include "pnmpc/core/ocp.hpp"

namespace pnmpc::test {

enum class HessianMode { GaussNewton, LimitedMemory };

template <class Problem>
class SingleShootingNlp : public Ipopt::TNLP {
 public:
  using Dims = OcpDims<Problem>;
  using Model = typename Dims::Model;
  using State = typename Dims::State;
  using Input = typename Dims::Input;
  using Param = typename Dims::Param;
  static constexpr int kN = Dims::kN, kNu = Dims::kNu, kNdx = Dims::kNdx, kNv = Dims::kNv;
  static constexpr int kNr = Dims::kNr, kNrN = Dims::kNrN, kNc = Dims::kNc, kNcN = Dims::kNcN;
  template <int R>
  using Vec = Eigen::Matrix<double, R, 1>;
  template <int R, int C>
  using Mat = Eigen::Matrix<double, R, C>;

  SingleShootingNlp(const Problem& prob, std::vector<Param> params, const State& x0,
                    const Eigen::VectorXd& u_start, HessianMode hessian = HessianMode::GaussNewton)
      : hessian_(hessian),
        prob_(prob),
        ps_(std::move(params)),
        x0_(x0),
        u_start_(u_start),
        rk4_(prob.model(), prob.dt(), prob.substeps()) {
    // Rows of c_0 that u_0 reaches.
    Vec<kNc> c, lo, hi;
    Mat<kNc, kNdx> Cx;
    Mat<kNc, kNu> Cu;
    prob_.stageConstraints(0, x0_, u_start_.template head<kNu>(), ps_[0], c, lo, hi, Cx, Cu);
    for (int i = 0; i < kNc; ++i)
      if (Cu.row(i).norm() > 1e-12) rows0_.push_back(i);
    rows_ = static_cast<int>(rows0_.size()) + (kN - 1) * kNc + kNcN;
  }

  /// Solves with tight tolerances; returns Ipopt's status.
  Ipopt::ApplicationReturnStatus solve(Ipopt::SmartPtr<SingleShootingNlp> self) {
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
    app->Options()->SetNumericValue("tol", 1e-11);
    app->Options()->SetNumericValue("constr_viol_tol", 1e-12);
    app->Options()->SetIntegerValue("max_iter", 5000);
    app->Options()->SetIntegerValue("print_level", 0);
    app->Options()->SetStringValue("sb", "yes");
    app->Options()->SetStringValue(
        "hessian_approximation", hessian_ == HessianMode::GaussNewton ? "exact" : "limited-memory");
    app->Options()->SetStringValue("nlp_scaling_method", "none");
    // Solve the NLP as stated: no relaxation of the bounds (by default Ipopt relaxes every bound
    // by 1e-8 relative, which lowers the objective by ~ multiplier x 1e-8 per active row), and
    // no early stop at the acceptable level (1e-6) instead of tol.
    app->Options()->SetNumericValue("bound_relax_factor", 0.0);
    app->Options()->SetIntegerValue("acceptable_iter", 0);
    if (app->Initialize() != Ipopt::Solve_Succeeded) return Ipopt::Internal_Error;
    return app->OptimizeTNLP(self);
  }

  std::vector<State> rollout(const Eigen::VectorXd& u) const {
    std::vector<State> xs(kN + 1);
    xs[0] = x0_;
    for (int k = 0; k < kN; ++k)
      rk4_.integrate(xs[k], Input(u.template segment<kNu>(k * kNu)), xs[k + 1]);
    return xs;
  }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = kNv;
    m = rows_;
    nnz_jac = kNv * rows_;
    nnz_h = hessian_ == HessianMode::GaussNewton ? kNv * (kNv + 1) / 2 : 0;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index,
                       Ipopt::Number* gl, Ipopt::Number* gu) override {
    for (int k = 0; k < kN; ++k) {
      Input lo, hi;
      prob_.inputBounds(k, lo, hi);
      for (int i = 0; i < kNu; ++i) {
        xl[k * kNu + i] = std::isfinite(lo(i)) ? lo(i) : -2e19;
        xu[k * kNu + i] = std::isfinite(hi(i)) ? hi(i) : 2e19;
      }
    }
    evaluate(u_start_.data());
    for (int i = 0; i < rows_; ++i) {
      gl[i] = std::isfinite(lo_(i)) ? lo_(i) : -2e19;
      gu[i] = std::isfinite(hi_(i)) ? hi_(i) : 2e19;
    }
    return true;
  }
  bool get_starting_point(Ipopt::Index, bool, Ipopt::Number* x, bool, Ipopt::Number*,
                          Ipopt::Number*, Ipopt::Index, bool, Ipopt::Number*) override {
    for (int j = 0; j < kNv; ++j) x[j] = u_start_(j);
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    evaluate(x);
    f = f_;
    return true;
  }
  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    evaluate(x);
    for (int j = 0; j < kNv; ++j) g[j] = grad_(j);
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Number* g) override {
    evaluate(x);
    for (int i = 0; i < rows_; ++i) g[i] = c_(i);
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index,
                  Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override {
    if (values == nullptr) {
      for (int i = 0; i < rows_; ++i)
        for (int j = 0; j < kNv; ++j) {
          iRow[i * kNv + j] = i;
          jCol[i * kNv + j] = j;
        }
      return true;
    }
    evaluate(x);
    for (int i = 0; i < rows_; ++i)
      for (int j = 0; j < kNv; ++j) values[i * kNv + j] = jac_(i, j);
    return true;
  }
  /// Gauss-Newton Hessian of the Lagrangian: obj_factor * sum_k J_k' W_k J_k, dense lower
  /// triangle row by row; the multipliers are ignored (see the header comment).
  bool eval_h(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number obj_factor, Ipopt::Index,
              const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index* iRow, Ipopt::Index* jCol,
              Ipopt::Number* values) override {
    if (hessian_ != HessianMode::GaussNewton) return false;
    int idx = 0;
    if (values == nullptr) {
      for (int i = 0; i < kNv; ++i)
        for (int j = 0; j <= i; ++j) {
          iRow[idx] = i;
          jCol[idx] = j;
          ++idx;
        }
      return true;
    }
    evaluate(x);
    for (int i = 0; i < kNv; ++i)
      for (int j = 0; j <= i; ++j) values[idx++] = obj_factor * hess_(i, j);
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index, const Ipopt::Number* x,
                         const Ipopt::Number*, const Ipopt::Number*, Ipopt::Index,
                         const Ipopt::Number* g, const Ipopt::Number*, Ipopt::Number obj,
                         const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities*) override {
    status_ = status;
    iterations_ = ip_data != nullptr ? ip_data->iter_count() : -1;
    u_opt_ = Eigen::Map<const Eigen::VectorXd>(x, kNv);
    f_opt_ = obj;
    evaluate(x);
    active_rows_ = 0;
    for (int i = 0; i < rows_; ++i)
      if (std::abs(g[i] - hi_(i)) < 1e-7 || std::abs(g[i] - lo_(i)) < 1e-7) ++active_rows_;
  }

  Ipopt::SolverReturn status_ = Ipopt::INTERNAL_ERROR;
  Eigen::VectorXd u_opt_;
  double f_opt_ = 0.0;
  int active_rows_ = 0;  ///< general rows at a bound at Ipopt's solution
  int iterations_ = -1;  ///< Ipopt iterations of the last solve

 private:
  // Forward simulation with tangent sensitivities S_k = d x_k / d u (kNdx x kNv); with the
  // Gauss-Newton mode also the Hessian sum_k J_k' W_k J_k.
  void evaluate(const double* u) {
    const bool gn = hessian_ == HessianMode::GaussNewton;
    std::vector<State> xs(kN + 1);
    xs[0] = x0_;
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(kNdx, kNv);
    f_ = 0.0;
    grad_.setZero(kNv);
    if (gn) hess_.setZero(kNv, kNv);
    c_.setZero(rows_);
    lo_.setZero(rows_);
    hi_.setZero(rows_);
    jac_.setZero(rows_, kNv);
    int row = 0;
    for (int k = 0; k < kN; ++k) {
      const Input uk = Eigen::Map<const Input>(u + k * kNu);
      Vec<kNr> r, w;
      Mat<kNr, kNdx> Jx;
      Mat<kNr, kNu> Ju;
      prob_.stageResidual(k, xs[k], uk, ps_[k], r, Jx, Ju);
      prob_.stageWeights(k, w);
      f_ += 0.5 * r.dot(w.asDiagonal() * r);
      Eigen::MatrixXd J = Jx * S;
      J.middleCols(k * kNu, kNu) += Ju;
      grad_ += J.transpose() * (w.asDiagonal() * r);
      if (gn) hess_.noalias() += J.transpose() * w.asDiagonal() * J;
      Vec<kNc> c, lo, hi;
      Mat<kNc, kNdx> Cx;
      Mat<kNc, kNu> Cu;
      prob_.stageConstraints(k, xs[k], uk, ps_[k], c, lo, hi, Cx, Cu);
      const Eigen::MatrixXd CS = Cx * S;
      for (int i = 0; i < kNc; ++i) {
        if (k == 0 && std::find(rows0_.begin(), rows0_.end(), i) == rows0_.end()) continue;
        c_(row) = c(i);
        lo_(row) = lo(i);
        hi_(row) = hi(i);
        jac_.row(row) = CS.row(i);
        jac_.block(row, k * kNu, 1, kNu) += Cu.row(i);
        ++row;
      }
      typename Rk4<Model>::MatrixA A;
      typename Rk4<Model>::MatrixB B;
      rk4_.integrate(xs[k], uk, xs[k + 1], A, B);
      const Eigen::MatrixXd Sn = A * S;
      S = Sn;
      S.middleCols(k * kNu, kNu) += B;
    }
    Vec<kNrN> r, w;
    Mat<kNrN, kNdx> Jx;
    prob_.terminalResidual(xs[kN], ps_[kN], r, Jx);
    prob_.terminalWeights(w);
    f_ += 0.5 * r.dot(w.asDiagonal() * r);
    const Eigen::MatrixXd JN = Jx * S;
    grad_ += JN.transpose() * (w.asDiagonal() * r);
    if (gn) hess_.noalias() += JN.transpose() * w.asDiagonal() * JN;
    Vec<kNcN> c, lo, hi;
    Mat<kNcN, kNdx> Cx;
    prob_.terminalConstraints(xs[kN], ps_[kN], c, lo, hi, Cx);
    c_.segment(row, kNcN) = c;
    lo_.segment(row, kNcN) = lo;
    hi_.segment(row, kNcN) = hi;
    jac_.middleRows(row, kNcN) = Cx * S;
  }

  HessianMode hessian_;
  const Problem& prob_;
  std::vector<Param> ps_;
  State x0_;
  Eigen::VectorXd u_start_;
  Rk4<Model> rk4_;
  std::vector<int> rows0_;
  int rows_ = 0;
  double f_ = 0.0;
  Eigen::VectorXd grad_, c_, lo_, hi_;
  Eigen::MatrixXd jac_, hess_;
};

}  // namespace pnmpc::test
