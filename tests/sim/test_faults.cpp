// Faults in simulation (robustness issue): each fault is a scenario with its expected outcome
// written here. Quad (two pairs) or tilted hexa (two pairs), NMPC with hard FoV rows, geometric
// detection at 30 Hz, feature EKF in the loop. Expected of every fault: visibility kept (true FoV
// violation <= 0 for every pair), no command beyond the true bounds, no QP failure, position
// error bounded. The summaries are printed for docs/robustness.md.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "controller_registry.hpp"
#include "pnmpc/sim/scenario_yaml.hpp"

namespace pnmpc::sim {
namespace {

struct Fault {
  const char* name;
  const char* vehicle;  // the vehicle block
  const char* plant;    // extra plant keys
  const char* extra;    // extra top-level blocks (wind, estimate)
  const char* down;     // extra keys of the down camera
  double max_rmse;      // [m] expected bound on the position RMSE
};

std::string scenarioYaml(const Fault& f) {
  return std::string("name: fault\nduration: 8.0\nseed: 5\n") + f.vehicle +
         "plant:\n  step: 0.0005\n" + f.plant + f.extra + R"(cameras:
  - name: front
    intrinsics: {fx: 400, fy: 400, cx: 320, cy: 240, width: 640, height: 480}
    extrinsics:
      R_BC: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]
      p_BC: [0.1, 0.0, 0.0]
    fov_margin_deg: 6
  - name: down
    intrinsics: {fx: 400, fy: 400, cx: 320, cy: 240, width: 640, height: 480}
    extrinsics:
      R_BC: [[0, -1, 0], [-1, 0, 0], [0, 0, -1]]
      p_BC: [0.0, 0.0, -0.05]
    fov_margin_deg: 6
)" + f.down +
         R"(markers:
  - {name: wall, id: 1, size: 0.3, position: [3.0, 0.0, 1.2], normal: [-1, 0, 0]}
  - {name: ground, id: 2, size: 0.2, position: [0.0, 0.0, 0.0], normal: [0, 0, 1]}
pairs:
  - {camera: front, marker: wall}
  - {camera: down, marker: ground}
controller:
  type: nmpc
  horizon: 20
  dt: 0.1
  weights:
    position: [30, 30, 5]
reference:
  type: waypoints
  waypoints:
    - {t: 0.5, position: [0.0, 0.0, 1.0]}
    - {t: 3.0, position: [0.4, 0.3, 1.0]}
    - {t: 5.5, position: [0.0, -0.3, 1.0]}
    - {t: 7.5, position: [0.0, 0.0, 1.0]}
initial:
  position: [0.0, 0.0, 1.0]
)";
}

constexpr const char* kQuad = "vehicle:\n  preset: quadrotor_x\n";
constexpr const char* kHexa = "vehicle:\n  preset: tilted_hexarotor\n";

const Fault kFaults[] = {
    {"nominal", kQuad, "", "", "", 0.15},
    {"mass +20%", kQuad, "  mass_scale: 1.2\n", "", "", 0.4},  // no integral action: a sag
    {"inertia +30%", kQuad, "  inertia_scale: 1.3\n", "", "", 0.15},
    {"inertia -30%", kQuad, "  inertia_scale: 0.7\n", "", "", 0.15},
    // 3 m/s on 0.1 m^2 with a drag coefficient of 1.1: 0.5 * 1.2 * 1.1 * 0.1 * 3^2 = 0.6 N.
    {"3 m/s gust", kQuad, "",
     "wind:\n  gusts:\n    - {start: 2.0, duration: 1.5, force: [0.6, 0.0, 0.0]}\n", "", 0.15},
    {"hexa rotor at 70%", kHexa, "  thrust_efficiency: [0.7, 1.0, 1.0, 1.0, 1.0, 1.0]\n", "", "",
     0.3},
    {"2 s camera dropout", kQuad, "", "", "    dropouts:\n      - {start: 2.5, duration: 2.0}\n",
     0.15},
    {"10 ms latency", kQuad, "", "estimate:\n  position_std: 0.001\n  latency: 0.01\n", "", 0.15},
    {"pixel noise x2", kQuad, "", "", "    pixel_noise: 2.0\n", 0.15},
};

class Faults : public ::testing::TestWithParam<int> {};

TEST_P(Faults, VisibilityKeptBoundsHeldErrorBounded) {
  const Fault& f = kFaults[GetParam()];
  SCOPED_TRACE(f.name);
  const Scenario s = parseScenario(scenarioYaml(f), "fault.yaml");
  auto ctrl = makeController(s);
  RunOptions opt;
  opt.progress = false;
  const Summary sum = simulate(s, *ctrl, opt);
  std::printf(
      "fault | %s | fov_max %.3f | visible %.3f | rmse %.3f m | qp_failures %ld | softened %ld | "
      "recovery %ld\n",
      f.name, sum.fov_max_violation, sum.visible_fraction, sum.position_rmse, sum.qp_failures,
      sum.softened_steps, sum.recovery_steps);
  EXPECT_LE(sum.fov_max_violation, 0.0);
  EXPECT_EQ(sum.thrust_bound_violation, 0.0);
  EXPECT_EQ(sum.rate_bound_violation, 0.0);
  EXPECT_EQ(sum.qp_failures, 0);
  EXPECT_LT(sum.position_rmse, f.max_rmse);
}

INSTANTIATE_TEST_SUITE_P(Robustness, Faults,
                         ::testing::Range(0,
                                          static_cast<int>(sizeof(kFaults) / sizeof(kFaults[0]))));

}  // namespace
}  // namespace pnmpc::sim
