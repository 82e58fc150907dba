// SQP to convergence on the same condensed Gauss-Newton QPs as the RTI driver.
//
// Iteration: linearise and condense at the iterate, solve the QP (warm-started; softened if
// infeasible), test the KKT conditions of the NLP at the iterate with the QP multipliers
// (stationarity of the reduced Lagrangian |h - yb - A'y|_inf, which is exact because the
// Gauss-Newton gradient J'Wr is the exact cost gradient; feasibility = largest shooting gap,
// initial-state mismatch or row violation; complementarity = largest |y * slack|), then a
// backtracking Armijo line search on the exact L1 merit
//   phi(z) = f(z) + mu (|x0 ⊟ x_0|_1 + sum |Phi(x_k,u_k) ⊟ x_k+1|_1 + sum row violations),
// with the directional derivative D = grad f'p - mu (infeasibility - linearised infeasibility
// at the step), negative whenever mu exceeds the multipliers (mu = margin * max(|y|, |lambda|),
// never decreased within a solve).
#pragma once

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "pnmpc/core/shooting.hpp"

namespace pnmpc {

struct SqpSettings : SolverSettings {
  int max_iterations = 200;
  /// Wall-clock budget of one solve() in microseconds (<= 0: none). Checked before every SQP
  /// iteration after the first, so one solve takes at most the budget plus one iteration (each
  /// bounded by the QP's own cap and budget, `qp`); then TimeBudget, last accepted iterate kept.
  double time_budget_us = 0.0;
  double tol_stationarity = 1e-8;
  double tol_feasibility = 1e-10;
  double tol_complementarity = 1e-8;
  double armijo = 1e-4;         ///< sufficient-decrease fraction
  double backtrack = 0.5;       ///< step reduction per trial
  double min_step = 1e-10;      ///< below this the line search fails
  double penalty_margin = 1.5;  ///< mu >= margin * largest multiplier
  /// Non-monotone Armijo (Grippo et al. 1986): compare with the largest merit of the last
  /// `merit_memory` iterates (1 = monotone). Avoids the Maratos effect of the L1 merit, which
  /// otherwise cuts the full steps near the solution.
  int merit_memory = 5;

  void validate() const {
    SolverSettings::validate();
    if (max_iterations < 1) throw std::invalid_argument("max_iterations: must be >= 1");
    if (std::isnan(time_budget_us)) throw std::invalid_argument("time_budget_us: is NaN");
    if (!(backtrack > 0.0 && backtrack < 1.0))
      throw std::invalid_argument("backtrack: must be in (0, 1)");
    if (!(armijo > 0.0 && armijo < 1.0)) throw std::invalid_argument("armijo: must be in (0, 1)");
    if (merit_memory < 1) throw std::invalid_argument("merit_memory: must be >= 1");
  }
};

template <class Problem>
class SqpSolver {
 public:
  using Core = detail::Shooting<Problem>;
  using State = typename Core::State;
  using Input = typename Core::Input;
  using Tangent = typename Core::Tangent;
  using Param = typename Core::Param;
  static constexpr int kN = Core::kN, kNu = Core::kNu, kNv = Core::kNv, kNg = Core::kNg;

  explicit SqpSolver(const Problem& problem, const SqpSettings& settings = {})
      : core_(problem, settings), settings_(settings) {
    settings_.validate();
  }

  void initialize(const State& x0, const Input& u) { core_.initialize(x0, u); }
  void setTrajectory(const std::vector<State>& xs, const std::vector<Input>& us) {
    core_.setTrajectory(xs, us);
  }
  void setParameter(int k, const Param& p) { core_.setParameter(k, p); }

  /// Solves the OCP for the initial state x0 from the stored trajectory (kept on failure of
  /// the input checks; otherwise the last accepted iterate is stored).
  SqpStatus solve(const State& x0) noexcept {
    const auto t0 = Clock::now();
    info_ = SqpInfo{};
    const SqpStatus st = run(x0, t0);
    info_.status = st;
    info_.time_us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
    return st;
  }

  const SqpInfo& info() const noexcept { return info_; }
  const std::vector<State>& states() const noexcept { return core_.states(); }
  const std::vector<Input>& inputs() const noexcept { return core_.inputs(); }
  const Core& core() const noexcept { return core_; }

 private:
  using Clock = std::chrono::steady_clock;

  SqpStatus run(const State& x0, Clock::time_point t0) noexcept {
    if (!core_.parametersFinite()) return SqpStatus::InvalidParameters;
    State x0n;
    double deviation = 0.0;
    if (!core_.checkMeasurement(x0, x0n, deviation)) return SqpStatus::InvalidMeasurement;
    double mu = 0.0;
    for (int it = 0; it < settings_.max_iterations; ++it) {
      if (it > 0 && settings_.time_budget_us > 0.0 &&
          std::chrono::duration<double, std::micro>(Clock::now() - t0).count() >
              settings_.time_budget_us)
        return SqpStatus::TimeBudget;
      double cost = 0.0;
      if (!core_.linearizeAndCondense(cost)) return SqpStatus::LinearizationFailed;
      Tangent dx0;
      core_.model().difference(x0n, core_.states()[0], dx0);
      const detail::QpOutcome out = core_.solveQp(dx0, Core::Start::Warm);
      ++info_.iterations;
      info_.qp_iterations += out.iterations;
      info_.softened = info_.softened || out.softened;
      info_.slack_total = out.slack_total;
      if (out.status != qp::QpStatus::Optimal) return SqpStatus::QpFailure;

      double f = 0.0, infeas_l1 = 0.0, infeas_inf = 0.0;
      if (!core_.evaluate(core_.states(), core_.inputs(), x0n, f, infeas_l1, infeas_inf))
        return SqpStatus::LinearizationFailed;
      kkt(infeas_inf);
      info_.objective = f;
      info_.merit = f + mu * infeas_l1;
      if (info_.stationarity <= settings_.tol_stationarity &&
          info_.feasibility <= settings_.tol_feasibility &&
          info_.complementarity <= settings_.tol_complementarity)
        return SqpStatus::Converged;

      // Penalty above the multipliers of the rows and of the shooting equations.
      core_.condensing().dynamicsMultipliers(core_.dx(), core_.du(), core_.rowDuals(),
                                             core_.lambda());
      double ymax = kNg > 0 ? core_.rowDuals().template lpNorm<Eigen::Infinity>() : 0.0;
      for (const Tangent& l : core_.lambda())
        ymax = std::max(ymax, l.template lpNorm<Eigen::Infinity>());
      mu = std::max(mu, settings_.penalty_margin * ymax);
      info_.penalty = mu;

      double lin = 0.0, lin_max = 0.0;
      if (out.softened) core_.linearizedViolation(lin, lin_max);
      const double D = core_.costDirectionalDerivative() - mu * (infeas_l1 - lin);
      // Reference merit: the largest of the last iterates, re-weighted with the current mu.
      hist_f_[it % kMaxMemory] = f;
      hist_c_[it % kMaxMemory] = infeas_l1;
      const int mem = std::max(1, std::min(settings_.merit_memory, std::min(it + 1, kMaxMemory)));
      double phi0 = f + mu * infeas_l1;
      for (int j = 1; j < mem; ++j) {
        const int i = (it - j) % kMaxMemory;
        phi0 = std::max(phi0, hist_f_[i] + mu * hist_c_[i]);
      }
      // Rounding in the merit (sums of O(|f|) terms) must not stall tiny final steps.
      const double noise = 1e-13 * std::max(1.0, std::abs(phi0));
      double alpha = 1.0;
      for (;;) {
        trial(alpha);
        double ft = 0.0, tl1 = 0.0, tinf = 0.0;
        const bool ok =
            core_.evaluate(core_.trialStates(), core_.trialInputs(), x0n, ft, tl1, tinf);
        const double phi = ft + mu * tl1;
        // D >= 0 only from rounding at a (nearly) stationary point: accept the full step.
        if (ok && (D >= 0.0 || phi <= phi0 + settings_.armijo * alpha * D + noise)) {
          info_.merit = phi;
          info_.objective = ft;
          break;
        }
        alpha *= settings_.backtrack;
        if (alpha < settings_.min_step) return SqpStatus::LineSearchFailed;
      }
      info_.last_step = alpha;
      core_.mutableStates() = core_.trialStates();
      core_.mutableInputs() = core_.trialInputs();
    }
    return SqpStatus::MaxIterations;
  }

  void trial(double alpha) noexcept {
    const auto& xs = core_.states();
    const auto& us = core_.inputs();
    auto& tx = core_.trialStates();
    auto& tu = core_.trialInputs();
    for (int k = 0; k <= kN; ++k) {
      const Tangent d = alpha * core_.dx()[k];
      core_.model().retract(xs[k], d, tx[k]);
    }
    for (int k = 0; k < kN; ++k) tu[k] = us[k] + alpha * core_.du().template segment<kNu>(k * kNu);
  }

  // KKT residuals at the iterate with the multipliers of its QP.
  void kkt(double infeas_inf) noexcept {
    const auto& cond = core_.condensing();
    const auto& yb = core_.boundDuals();
    const auto& yc = core_.rowDualsScaled();
    double stat = 0.0;
    for (int j = 0; j < kNv; ++j) {
      double g = core_.gradient()(j) - yb(j);
      if (kNg > 0) g -= cond.A.col(j).dot(yc);
      stat = std::max(stat, std::abs(g));
    }
    double comp = 0.0;
    for (int j = 0; j < kNv; ++j) {
      if (yb(j) > 0.0) comp = std::max(comp, std::abs(yb(j) * core_.lbu()(j)));
      if (yb(j) < 0.0) comp = std::max(comp, std::abs(yb(j) * core_.ubu()(j)));
    }
    for (int g = 0; g < kNg; ++g) {
      if (yc(g) > 0.0) comp = std::max(comp, std::abs(yc(g) * core_.lbA()(g)));
      if (yc(g) < 0.0) comp = std::max(comp, std::abs(yc(g) * core_.ubA()(g)));
    }
    info_.stationarity = stat;
    info_.feasibility = infeas_inf;
    info_.complementarity = comp;
  }

  static constexpr int kMaxMemory = 16;
  Core core_;
  SqpSettings settings_;
  SqpInfo info_;
  double hist_f_[kMaxMemory] = {};
  double hist_c_[kMaxMemory] = {};
};

}  // namespace pnmpc
