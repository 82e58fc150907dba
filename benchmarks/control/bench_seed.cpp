#include "bench_loop.hpp"

namespace pnmpc::bench {
namespace {

// The seed-size configuration of the public code behind the paper: plus quad, 1.23 kg, arm
// 0.23 m, J = diag(0.015, 0.015, 0.007), no camera, N = 10 x 0.1 s, one RK4 step, thrust in
// [0.166, 6.5] N with rotor-speed-dependent rate bounds; 1 m position steps.
GtmrParameters seedQuad() {
  GtmrParameters p;
  p.mass = 1.23;
  p.inertia = Eigen::Vector3d(0.015, 0.015, 0.007).asDiagonal();
  const double xs[4] = {0.23, 0.0, -0.23, 0.0}, ys[4] = {0.0, 0.23, 0.0, -0.23};
  for (int i = 0; i < 4; ++i) {
    RotorGeometry r;
    r.position = Eigen::Vector3d(xs[i], ys[i], 0.0);
    r.spin = i % 2 == 0 ? 1 : -1;
    r.drag_to_thrust = 0.016;
    p.rotors.push_back(r);
  }
  p.limits = presets::uniformLimits(4, 0.166, 6.5, -40.0, 40.0);
  p.limits.rate_kind = RateBoundKind::Motor;
  p.limits.motors.assign(4, presets::typicalMotor());
  return p;
}

void BM_SeedQuad(benchmark::State& state) {
  using C = PerceptiveController<4, 0, 10, true>;
  C::Config cfg;
  cfg.vehicle = seedQuad();
  cfg.dt = 0.1;
  cfg.substeps = 1;
  cfg.weights.position = Eigen::Vector3d(30, 30, 10);
  cfg.weights.velocity = cfg.weights.attitude = cfg.weights.angular_velocity =
      Eigen::Vector3d::Ones();
  cfg.weights.acceleration = cfg.weights.angular_acceleration = Eigen::Vector3d::Constant(1e-4);
  runLoop<C>(state, cfg, {}, hoverAt(1.0, 0.0, 1.0), hoverAt(0.0, 0.0, 1.0), 1500);
}

}  // namespace
}  // namespace pnmpc::bench

using namespace pnmpc::bench;

PNMPC_LOOP_BENCHMARK(BM_SeedQuad);
