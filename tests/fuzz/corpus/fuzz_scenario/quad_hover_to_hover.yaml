# Scenario 1 (paper Sec. V-B, Figs. 3-4): a quadrotor with a front and a down camera keeps a wall
# marker and a ground marker in view while it is asked to hover far to the side: the hover-to-hover
# reference is infeasible under the visibility constraints, so the NMPC deviates from it.
name: quad_hover_to_hover
duration: 14.0
seed: 1
vehicle:
  preset: quadrotor_x
plant:                      # the true vehicle differs from the controller's model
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
  - name: front             # optical axis along x_B
    intrinsics: {fx: 400, fy: 400, cx: 320, cy: 240, width: 640, height: 480}
    extrinsics:
      R_BC: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]
      p_BC: [0.1, 0.0, 0.0]
    fov_margin_deg: 3
    rate: 30
    pixel_noise: 1.0
    detector: aruco
  - name: down              # optical axis along -z_B
    intrinsics: {fx: 400, fy: 400, cx: 320, cy: 240, width: 640, height: 480}
    extrinsics:
      R_BC: [[0, -1, 0], [-1, 0, 0], [0, 0, -1]]
      p_BC: [0.0, 0.0, -0.05]
    fov_margin_deg: 3
    rate: 30
    pixel_noise: 1.0
    detector: aruco
markers:
  - {name: wall, id: 1, size: 0.30, position: [3.0, 0.0, 1.2], normal: [-1, 0, 0]}
  - {name: ground, id: 2, size: 0.20, position: [0.0, 0.0, 0.0], normal: [0, 0, 1]}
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
  rate: 500
  weights:
    position: [30, 30, 5]   # (x, y) tracked more tightly than z, as in the paper
    attitude: [1, 1, 1]
    cos_beta: 1.0
    cos_beta_rate: 0.1
reference:
  type: waypoints
  waypoints:
    - {t: 1.0, position: [0.0, 0.0, 1.0]}
    - {t: 4.0, position: [0.0, 2.0, 1.0]}
    - {t: 7.0, position: [0.0, 2.0, 1.0]}
    - {t: 10.0, position: [0.0, -2.0, 1.0]}
    - {t: 13.0, position: [0.0, 0.0, 1.0]}
initial:
  position: [0.0, 0.0, 1.0]
