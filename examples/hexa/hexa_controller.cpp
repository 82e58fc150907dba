// A tilted-hexarotor flight-stack loop around pnmpc: hovering rolled by 20 degrees (the fully
// actuated vehicle holds any attitude its thrust bounds allow) while three features stay in the
// field of view of two cameras. As in examples/quad, the plant is the library's model.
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
  return c;
}

pnmpc::Quat roll(double deg) {
  const double a = 0.5 * deg * 3.14159265358979 / 180.0;
  return pnmpc::Quat(std::cos(a), std::sin(a), 0.0, 0.0);
}

}  // namespace

int main() {
  using Controller = pnmpc::PerceptiveController<6, 3, 20>;
  Controller::Config cfg;
  cfg.vehicle = pnmpc::presets::tiltedHexarotor();
  cfg.dt = 0.05;
  cfg.weights.attitude = Eigen::Vector3d::Constant(5.0);
  Eigen::Matrix3d front, down;
  front << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  down << 0, -1, 0, -1, 0, 0, 0, 0, -1;
  cfg.cameras = {camera(front, {0.15, 0.0, 0.0}), camera(down, {0.0, 0.0, -0.08})};
  cfg.pairs = {pnmpc::PairConfig{0, true}, pnmpc::PairConfig{1, true}, pnmpc::PairConfig{1, true}};
  Controller ctrl(cfg);

  const pnmpc::Gtmr<6> model(cfg.vehicle);
  const pnmpc::Rk4<pnmpc::Gtmr<6>> plant(model, 0.002);
  pnmpc::Gtmr<6>::Thrusts hover;
  model.hoverThrusts(pnmpc::quatIdentity(), hover);
  Controller::State x = model.makeState({0.0, 0.0, 1.2}, pnmpc::quatIdentity(), hover);
  ctrl.reset(x);
  ctrl.setFeatureWorld(0, {3.0, 0.0, 1.2});
  ctrl.setFeatureWorld(1, {0.25, 0.0, 0.0});
  const double T = 0.002;
  int failures = 0;
  for (int k = 0; k <= 4000; ++k) {
    const double t = k * T;
    // the third feature moves back and forth on the ground
    const double w = 2.0 * 3.14159265358979 / 8.0;
    ctrl.setFeatureWorld(2, {-0.25, 0.3 * std::sin(w * t), 0.0},
                         {0.0, 0.3 * w * std::cos(w * t), 0.0});
    for (int i = 0; i <= Controller::kHorizon; ++i) {
      pnmpc::ReferencePoint r;
      r.p = Eigen::Vector3d(0.0, 0.0, 1.2);
      r.q = roll((t + i * cfg.dt) > 1.0 ? 20.0 : 0.0);
      ctrl.setReference(i, r);
    }
    const pnmpc::Status st = ctrl.step(x);
    failures += pnmpc::planUpdated(st) ? 0 : 1;
    if (k % 500 == 0) {
      const Eigen::Vector3d rpy = pnmpc::quatToRotation(x.segment<4>(3)).eulerAngles(2, 1, 0);
      std::printf("t = %4.1f s  roll %6.2f deg  thrusts [", t, rpy(2) * 180.0 / 3.14159265358979);
      for (int i = 0; i < 6; ++i) std::printf(" %5.2f", x(13 + i));
      std::printf(" ] N  %s\n", pnmpc::toString(st));
    }
    Controller::State next;
    plant.integrate(x, ctrl.command(), next);
    x = next;
  }
  std::printf("done: %d steps without a plan update\n", failures);
  return failures == 0 ? 0 : 1;
}
