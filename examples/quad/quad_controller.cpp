// A quadrotor flight-stack loop around pnmpc: what an onboard program does at 500 Hz.
// The "hardware" here is the library's own GTMR model integrated with RK4 (swap in your state
// estimator and motor driver); the features are two markers at known world positions (swap in
// your detector + feature EKF and call setFeatureFromCamera instead).
#include <chrono>
#include <cmath>
#include <cstdio>

#include "pnmpc/control/controller.hpp"
#include "pnmpc/core/integrator.hpp"
#include "pnmpc/model/presets.hpp"

namespace {

pnmpc::CameraConfig camera(const Eigen::Matrix3d& R_BC, const Eigen::Vector3d& p_BC) {
  pnmpc::CameraConfig c;
  c.intrinsics.fx = c.intrinsics.fy = 400.0;
  c.intrinsics.cx = 320.0;
  c.intrinsics.cy = 240.0;
  c.intrinsics.width = 640;
  c.intrinsics.height = 480;
  c.extrinsics.R_BC = R_BC;
  c.extrinsics.p_BC = p_BC;
  c.fov_margin = 3.0 * 3.14159265358979 / 180.0;
  return c;
}

}  // namespace

int main() {
  using Controller = pnmpc::PerceptiveController<4, 2, 20>;
  Controller::Config cfg;
  cfg.vehicle = pnmpc::presets::quadrotorX();
  cfg.dt = 0.05;
  cfg.weights.position = Eigen::Vector3d(30.0, 30.0, 5.0);
  Eigen::Matrix3d front, down;
  front << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  down << 0, -1, 0, -1, 0, 0, 0, 0, -1;
  cfg.cameras = {camera(front, {0.1, 0.0, 0.0}), camera(down, {0.0, 0.0, -0.05})};
  cfg.pairs = {pnmpc::PairConfig{0, true}, pnmpc::PairConfig{1, true}};
  Controller ctrl(cfg);  // throws std::invalid_argument naming a bad field

  const pnmpc::Gtmr<4> model(cfg.vehicle);
  const pnmpc::Rk4<pnmpc::Gtmr<4>> plant(model, 0.002);
  pnmpc::Gtmr<4>::Thrusts hover;
  model.hoverThrusts(pnmpc::quatIdentity(), hover);
  Controller::State x = model.makeState({0.0, 0.0, 1.0}, pnmpc::quatIdentity(), hover);
  ctrl.reset(x);
  ctrl.setFeatureWorld(0, {3.0, 0.0, 1.2});  // wall marker, front camera
  ctrl.setFeatureWorld(1, {0.0, 0.0, 0.0});  // ground marker, down camera

  const double T = 0.002;  // 500 Hz
  int failures = 0;
  double worst_us = 0.0;
  for (int k = 0; k <= 3000; ++k) {
    const double t = k * T;
    for (int i = 0; i <= Controller::kHorizon; ++i) {  // hover 2 m to the side from t = 1 s
      pnmpc::ReferencePoint r;
      r.p = Eigen::Vector3d(0.0, (t + i * cfg.dt) > 1.0 ? 2.0 : 0.0, 1.0);
      ctrl.setReference(i, r);
    }
    ctrl.prepare();                               // before the measurement
    const pnmpc::Status st = ctrl.feedback(x);    // the measurement-to-command latency
    const Controller::Input& u = ctrl.command();  // thrust rates, within the rate bounds
    const pnmpc::ControllerInfo& info = ctrl.info();
    worst_us = std::max(worst_us, info.prepare_time_us + info.feedback_time_us);
    failures += pnmpc::planUpdated(st) ? 0 : 1;
    if (k % 250 == 0)
      std::printf(
          "t = %4.1f s  p = (%5.2f %5.2f %5.2f)  %-16s  prepare %6.1f us  feedback %6.1f us\n", t,
          x(0), x(1), x(2), pnmpc::toString(st), info.prepare_time_us, info.feedback_time_us);
    Controller::State next;
    plant.integrate(x, u, next);
    x = next;
  }
  std::printf("done: %d steps without a plan update, worst step %.1f us\n", failures, worst_us);
  return failures == 0 ? 0 : 1;
}
