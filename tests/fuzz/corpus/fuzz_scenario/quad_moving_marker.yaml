# Scenario 2 (paper Sec. V-C, Figs. 5-6, Table I): the quadrotor stays 1 m above a ground marker
# that moves back and forth at about 0.5 m/s on average (4 |A| / T = 4 * 1.75 / 14), with its yaw
# left free (the reference yaw is the last estimated one), while its front camera keeps the wall
# marker in view.
name: quad_moving_marker
duration: 28.0
seed: 2
vehicle:
  preset: quadrotor_x
plant:
  mass_scale: 1.03
  inertia_scale: 1.05
  thrust_efficiency: [0.98, 1.0, 0.99, 1.01]
  step: 0.0005
estimate:
  position_std: 0.002
  attitude_std_deg: 0.1
  velocity_std: 0.005
  angular_velocity_std: 0.005
  latency: 0.002
cameras:
  - name: front
    intrinsics: {fx: 400, fy: 400, cx: 320, cy: 240, width: 640, height: 480}
    extrinsics:
      R_BC: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]
      p_BC: [0.1, 0.0, 0.0]
    fov_margin_deg: 3
    detector: aruco
  - name: down
    intrinsics: {fx: 400, fy: 400, cx: 320, cy: 240, width: 640, height: 480}
    extrinsics:
      R_BC: [[0, -1, 0], [-1, 0, 0], [0, 0, -1]]
      p_BC: [0.0, 0.0, -0.05]
    fov_margin_deg: 3
    detector: aruco
markers:
  - {name: wall, id: 1, size: 0.30, position: [3.0, 0.0, 1.2], normal: [-1, 0, 0]}
  - name: ground
    id: 2
    size: 0.20
    position: [0.0, 0.0, 0.0]
    normal: [0, 0, 1]
    motion: {type: back_and_forth, amplitude: [0.6, 1.65, 0.0], period: 14.0}
pairs:
  - {camera: front, marker: wall}
  - {camera: down, marker: ground}
ekf:
  covariance: paper
  isotropic_std: 0.02
controller:
  type: nmpc
  horizon: 20
  dt: 0.05
  weights:
    position: [30, 30, 10]
reference:
  type: track_marker
  marker: ground
  offset: [0.0, 0.0, 1.0]
initial:
  position: [0.0, 0.0, 1.0]
