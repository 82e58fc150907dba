// A small valid scenario for the simulator tests (geometric detection, a few seconds).
#pragma once

#include <string>

namespace pnmpc::test {

inline std::string baseScenarioYaml(const std::string& controller_type = "nmpc",
                                    double duration = 2.0) {
  return R"(name: test_two_pairs
duration: )" +
         std::to_string(duration) +
         R"(
seed: 3
vehicle:
  preset: quadrotor_x
plant:
  mass_scale: 1.02
  thrust_efficiency: [1.0, 0.99, 1.0, 1.01]
  step: 0.0005
estimate:
  position_std: 0.001
  latency: 0.002
cameras:
  - name: front
    intrinsics: {fx: 400, fy: 400, cx: 320, cy: 240, width: 640, height: 480}
    extrinsics:
      R_BC: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]
      p_BC: [0.1, 0.0, 0.0]
    detector: geometric
  - name: down
    intrinsics: {fx: 400, fy: 400, cx: 320, cy: 240, width: 640, height: 480}
    extrinsics:
      R_BC: [[0, -1, 0], [-1, 0, 0], [0, 0, -1]]
      p_BC: [0.0, 0.0, -0.05]
    fov_margin_deg: 2
markers:
  - {name: wall, id: 1, size: 0.3, position: [3.0, 0.0, 1.2], normal: [-1, 0, 0]}
  - name: ground
    id: 2
    size: 0.2
    position: [0.0, 0.0, 0.0]
pairs:
  - {camera: front, marker: wall}
  - {camera: down, marker: ground, fov_constraint: true}
controller:
  type: )" +
         controller_type +
         R"(
  horizon: 20
  dt: 0.05
  weights:
    position: [30, 30, 5]
reference:
  type: waypoints
  waypoints:
    - {t: 0.2, position: [0.0, 0.0, 1.0]}
    - {t: 1.5, position: [0.0, 0.3, 1.0]}
)";
}

}  // namespace pnmpc::test
