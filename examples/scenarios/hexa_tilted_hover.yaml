# Scenario 3 (paper Sec. V-E, Figs. 8-10): a fully actuated tilted-propeller hexarotor with a front
# and a down camera keeps a wall marker and two ground markers (one static, one moving) in view
# while it is asked to hover rolled by 22 degrees and then pitched by 20. With gamma_min raised to
# 1 N the 22-degree roll is just beyond what the thrust bounds allow (a 22-degree hover needs
# about 0.75 N on two rotors), so the bounds become active while tilted.
name: hexa_tilted_hover
duration: 26.0
seed: 3
vehicle:
  preset: tilted_hexarotor
  limits: {gamma_min: 1.0, gamma_max: 12.0, rate_min: -60.0, rate_max: 60.0}
plant:
  mass_scale: 1.02
  inertia_scale: 1.05
  thrust_efficiency: [1.0, 0.98, 1.0, 1.01, 0.99, 1.0]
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
      p_BC: [0.15, 0.0, 0.0]
    fov_margin_deg: 7
    detector: aruco
  - name: down
    intrinsics: {fx: 400, fy: 400, cx: 320, cy: 240, width: 640, height: 480}
    extrinsics:
      R_BC: [[0, -1, 0], [-1, 0, 0], [0, 0, -1]]
      p_BC: [0.0, 0.0, -0.08]
    fov_margin_deg: 7
    detector: aruco
markers:
  - {name: wall, id: 1, size: 0.30, position: [3.0, 0.0, 1.2], normal: [-1, 0, 0]}
  - {name: ground_static, id: 2, size: 0.15, position: [0.25, 0.0, 0.0], normal: [0, 0, 1]}
  - name: ground_moving
    id: 3
    size: 0.15
    position: [-0.25, 0.0, 0.0]
    normal: [0, 0, 1]
    motion: {type: back_and_forth, amplitude: [0.0, 0.3, 0.0], period: 8.0}
pairs:
  - {camera: front, marker: wall}
  - {camera: down, marker: ground_static}
  - {camera: down, marker: ground_moving}
controller:
  type: nmpc
  horizon: 20
  dt: 0.05
  # While tilted, the thrust bounds come and go along the horizon: with the default 4 working-set
  # changes a Riccati step may make, 10 % of the steps failed their check and fell back to the
  # QP (the slowest steps, about 2.5x a held one) and 19 % condensed after a QP with more
  # changes; 16 cuts both (docs/results.md, scenario 3).
  riccati_max_changes: 16
  weights:
    position: [30, 30, 30]
    attitude: [5, 5, 5]
reference:
  type: waypoints
  waypoints:
    - {t: 2.0, position: [0.0, 0.0, 1.2], rpy_deg: [0, 0, 0]}
    - {t: 6.0, position: [0.0, 0.0, 1.2], rpy_deg: [26, 0, 0]}
    - {t: 12.0, position: [0.0, 0.0, 1.2], rpy_deg: [26, 0, 0]}
    - {t: 16.0, position: [0.0, 0.0, 1.2], rpy_deg: [0, -24, 0]}
    - {t: 21.0, position: [0.0, 0.0, 1.2], rpy_deg: [0, -24, 0]}
    - {t: 24.0, position: [0.0, 0.0, 1.2], rpy_deg: [0, 0, 0]}
initial:
  position: [0.0, 0.0, 1.2]
