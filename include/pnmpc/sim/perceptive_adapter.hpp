// ControllerHandle over a compiled PerceptiveController<N, P, H, Rates> (control/controller.hpp):
// the bridge between the run-time-sized simulator and the fixed-size controller.
#pragma once

#include <algorithm>

#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>

#include "pnmpc/control/controller.hpp"
#include "pnmpc/sim/controller_handle.hpp"
#include "pnmpc/sim/scenario.hpp"

namespace pnmpc::sim {

/// The controller configuration a scenario asks for.
template <class Controller>
typename Controller::Config controllerConfig(const Scenario& s) {
  typename Controller::Config c;
  c.vehicle = s.vehicle;
  c.dt = s.controller.dt;
  c.substeps = s.controller.substeps;
  c.sample_time = std::min(1.0 / s.controller.rate, s.controller.dt);
  c.weights = s.controller.weights;
  for (const SimCamera& cam : s.cameras) c.cameras.push_back(cam.config);
  for (const SimPair& p : s.pairs) {
    PairConfig pc;
    pc.camera = p.camera;
    pc.fov_constraint = p.fov_constraint;
    c.pairs.push_back(pc);
  }
  c.qp_max_iterations = s.controller.qp_max_iterations;
  c.qp_time_budget_us = s.controller.qp_time_budget_us;
  const std::string& start = s.controller.qp_start;  // one of these four (the parser's check)
  c.rti.qp_start = start == "hot"    ? QpStart::Hot
                   : start == "warm" ? QpStart::Warm
                   : start == "cold" ? QpStart::Cold
                                     : QpStart::Factored;
  c.rti.riccati_shortcut = s.controller.riccati_shortcut;
  c.rti.riccati_max_rows = s.controller.riccati_max_rows;
  c.rti.riccati_max_changes = s.controller.riccati_max_changes;
  return c;
}

/// Invariant: holds one controller; vectors crossing the interface have the controller's sizes
/// (checked; a wrong size is a programming error of the simulator and throws).
template <int NumRotors, int NumPairs, int Horizon, bool Rates>
class PerceptiveAdapter final : public ControllerHandle {
 public:
  using Controller = PerceptiveController<NumRotors, NumPairs, Horizon, Rates>;
  using State = typename Controller::State;

  explicit PerceptiveAdapter(const typename Controller::Config& config)
      : ctrl_(std::make_unique<Controller>(config)), dt_(config.dt) {}

  int numRotors() const noexcept override { return NumRotors; }
  int numPairs() const noexcept override { return NumPairs; }
  int horizon() const noexcept override { return Horizon; }
  double dt() const noexcept override { return dt_; }
  const char* name() const noexcept override { return "nmpc"; }

  void reset(const Eigen::VectorXd& x) override { ctrl_->reset(toState(x)); }
  void setReference(int k, const ReferenceSample& r) override {
    ReferencePoint p;
    p.p = r.p;
    p.v = r.v;
    p.a = r.a;
    p.q = r.q;
    p.omega = r.omega;
    p.omega_dot = r.omega_dot;
    ctrl_->setReference(k, p);
  }
  void setFeatureWorld(int j, const Eigen::Vector3d& p, const Eigen::Vector3d& v) override {
    ctrl_->setFeatureWorld(j, p, v);
  }
  void setFeatureFromCamera(int j, const Eigen::Vector3d& s, const Eigen::VectorXd& x,
                            const Eigen::Vector3d& v) override {
    ctrl_->setFeatureFromCamera(j, s, toState(x), v);
  }
  void setPairActive(int j, bool active) override { ctrl_->setPairActive(j, active); }

  StepReport step(const Eigen::VectorXd& x) override {
    const State xs = toState(x);
    const auto t0 = std::chrono::steady_clock::now();
    const Status st = ctrl_->step(xs);
    const double wall =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    const ControllerInfo& info = ctrl_->info();
    StepReport r;
    r.status = toString(st);
    r.failure = !planUpdated(st);
    r.softened = info.softened;
    r.recovering = info.recovering_pairs != 0;
    r.solve_time_us = wall;
    r.feedback_time_us = info.feedback_time_us;
    r.qp_iterations = info.qp_iterations;
    r.slack_total = info.slack_total;
    r.kind = stepKind(info.rti);
    r.decline = info.rti.riccati_decline;
    return r;
  }

  Eigen::VectorXd command() const override { return ctrl_->command(); }

 private:
  static State toState(const Eigen::VectorXd& x) {
    if (x.size() != State::RowsAtCompileTime)
      throw std::invalid_argument("PerceptiveAdapter: state of size " + std::to_string(x.size()));
    return x;
  }

  std::unique_ptr<Controller> ctrl_;  // heap: the controller's workspace is large
  double dt_;
};

template <int NumRotors, int NumPairs, int Horizon, bool Rates>
std::unique_ptr<ControllerHandle> makePerceptiveAdapter(const Scenario& s) {
  using A = PerceptiveAdapter<NumRotors, NumPairs, Horizon, Rates>;
  return std::make_unique<A>(controllerConfig<typename A::Controller>(s));
}

}  // namespace pnmpc::sim
