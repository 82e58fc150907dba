// Section readers of scenario_yaml.hpp, one per top-level key of the format.
#pragma once

#include <fstream>
#include <sstream>

#include "pnmpc/sim/scenario_yaml.hpp"

namespace pnmpc::sim {
namespace detail {

inline ActuatorLimits readLimits(const Field& f, int n, const ActuatorLimits* base) {
  MapReader m(f);
  ActuatorLimits l = base ? *base : ActuatorLimits{};
  const bool need = base == nullptr;
  auto scalar = [&](const char* key, double lo, double hi, std::vector<double>& out) {
    if (need || m.has(key))
      out.assign(n, m.number(key, lo, hi));
    else
      m.allow(key);
  };
  scalar("gamma_min", 0.0, 1e3, l.gamma_min);
  scalar("gamma_max", 0.0, 1e3, l.gamma_max);
  if (l.gamma_max[0] <= l.gamma_min[0]) m["gamma_max"].fail("must be > gamma_min");
  if (l.rate_kind == RateBoundKind::Constant) {
    scalar("rate_min", -1e5, 0.0, l.rate_min);
    scalar("rate_max", 0.0, 1e5, l.rate_max);
    if (!(l.rate_max[0] > l.rate_min[0])) m["rate_max"].fail("must be > rate_min");
  }
  m.finish();
  return l;
}

inline RotorGeometry readRotor(const Field& f) {
  MapReader m(f);
  RotorGeometry r;
  r.position = m["position"].vector<3>(-10.0, 10.0);
  r.alpha = m.number("alpha_deg", -90.0, 90.0, 0.0, false) * kDeg;
  r.beta = m.number("beta_deg", -90.0, 90.0, 0.0, false) * kDeg;
  r.spin = m["spin"].integer(-1, 1);
  if (r.spin == 0) m["spin"].fail("must be +1 or -1, got 0");
  r.drag_to_thrust = m.number("drag_to_thrust", 0.0, 1.0, 0.016, false);
  m.finish();
  return r;
}

inline GtmrParameters readVehicle(const Field& f) {
  MapReader m(f);
  GtmrParameters p;
  const bool preset = m.has("preset");
  if (preset) {
    const std::string name =
        m["preset"].choice({"quadrotor_x", "quadrotor_x_motor", "tilted_hexarotor"});
    if (name == "quadrotor_x") p = presets::quadrotorX();
    if (name == "quadrotor_x_motor") p = presets::quadrotorXMotorLimited();
    if (name == "tilted_hexarotor") p = presets::tiltedHexarotor();
    if (m.has("rotors")) m["rotors"].fail("cannot be given together with a preset");
  } else {
    const Field rotors = m["rotors"];
    rotors.requireSequence(4, 8);
    for (std::size_t i = 0; i < rotors.size(); ++i)
      p.rotors.push_back(readRotor(rotors.element(i)));
  }
  const int n = static_cast<int>(p.rotors.size());
  if (!preset || m.has("mass")) p.mass = m.number("mass", 0.0, 1000.0, true);
  if (!preset || m.has("inertia")) p.inertia = m["inertia"].vector<3>(1e-6, 1e3).asDiagonal();
  if (!preset || m.has("limits"))
    p.limits = readLimits(m["limits"], n, preset ? &p.limits : nullptr);
  if (m.has("fully_actuated")) p.fully_actuated = m["fully_actuated"].boolean();
  m.finish({"preset", "mass", "inertia", "limits", "fully_actuated", "rotors"});
  try {
    p.limits.validate(n);
  } catch (const std::invalid_argument& e) {
    f.fail(e.what());
  }
  return p;
}

inline PlantMismatch readPlant(const Field& f, int n) {
  PlantMismatch pm;
  if (!f.node().IsDefined()) return pm;
  MapReader m(f);
  pm.mass_scale = m.number("mass_scale", 0.5, 2.0, 1.0, false);
  pm.inertia_scale = m.number("inertia_scale", 0.5, 2.0, 1.0, false);
  pm.step = m.number("step", 1e-5, 0.01, 0.001, false);
  if (m.has("thrust_efficiency")) {
    const Field e = m["thrust_efficiency"];
    if (e.node().IsSequence()) {
      if (static_cast<int>(e.size()) != n)
        e.fail("must have one value per rotor (" + std::to_string(n) + "), got " +
               std::to_string(e.size()));
      for (std::size_t i = 0; i < e.size(); ++i)
        pm.thrust_efficiency.push_back(e.element(i).number(0.5, 1.5));
    } else {
      pm.thrust_efficiency.assign(n, e.number(0.5, 1.5));
    }
  }
  m.finish({"thrust_efficiency"});
  return pm;
}

inline WindConfig readWind(const Field& f) {
  WindConfig w;
  if (!f.node().IsDefined()) return w;
  MapReader m(f);
  if (m.has("mean_force")) w.mean_force = m["mean_force"].vector<3>(-100.0, 100.0);
  if (m.has("gusts")) {
    const Field g = m["gusts"];
    g.requireSequence(0, 100);
    for (std::size_t i = 0; i < g.size(); ++i) {
      MapReader gm(g.element(i));
      Gust gust;
      gust.start = gm.number("start", 0.0, 1e5);
      gust.duration = gm.number("duration", 0.0, 1e5, true);
      gust.force = gm["force"].vector<3>(-100.0, 100.0);
      gm.finish();
      w.gusts.push_back(gust);
    }
  }
  m.finish({"mean_force", "gusts"});
  return w;
}

inline EstimateNoise readEstimate(const Field& f) {
  EstimateNoise e;
  if (!f.node().IsDefined()) return e;
  MapReader m(f);
  e.position = m.number("position_std", 0.0, 1.0, 0.0, false);
  e.attitude = m.number("attitude_std_deg", 0.0, 10.0, 0.0, false) * kDeg;
  e.velocity = m.number("velocity_std", 0.0, 1.0, 0.0, false);
  e.angular_velocity = m.number("angular_velocity_std", 0.0, 1.0, 0.0, false);
  e.thrust = m.number("thrust_std", 0.0, 1.0, 0.0, false);
  e.latency = m.number("latency", 0.0, 0.2, 0.0, false);
  m.finish();
  return e;
}

inline Eigen::Matrix3d readRotationMatrix(const Field& f) {
  if (!f.node().IsDefined()) f.fail("missing (a 3x3 rotation matrix, a list of 3 rows)");
  if (!f.node().IsSequence() || f.size() != 3) f.fail("must be a list of 3 rows of 3 numbers");
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r) R.row(r) = f.element(r).vector<3>(-1.0, 1.0).transpose();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0.0)
    f.fail("must be a rotation matrix (orthonormal rows, determinant +1)");
  return R;
}

inline SimCamera readCamera(const Field& f) {
  MapReader m(f);
  SimCamera c;
  c.name = m["name"].string();
  {
    MapReader in(m["intrinsics"]);
    CameraIntrinsics& k = c.config.intrinsics;
    k.width = in["width"].integer(1, 10000);
    k.height = in["height"].integer(1, 10000);
    k.fx = in.number("fx", 0.0, 1e5, true);
    k.fy = in.number("fy", 0.0, 1e5, true);
    k.cx = in.number("cx", 0.0, k.width, true);
    k.cy = in.number("cy", 0.0, k.height, true);
    if (in.has("distortion")) {
      const Eigen::Matrix<double, 5, 1> d = in["distortion"].vector<5>(-10.0, 10.0);
      for (int i = 0; i < 5; ++i) k.distortion[i] = d(i);
    }
    in.finish({"distortion"});
  }
  {
    MapReader ex(m["extrinsics"]);
    c.config.extrinsics.R_BC = readRotationMatrix(ex["R_BC"]);
    c.config.extrinsics.p_BC = ex["p_BC"].vector<3>(-5.0, 5.0);
    ex.finish();
  }
  c.config.fov_half_angle_h = m.number("fov_half_angle_h_deg", 0.0, 89.0, 0.0, false) * kDeg;
  c.config.fov_half_angle_v = m.number("fov_half_angle_v_deg", 0.0, 89.0, 0.0, false) * kDeg;
  c.config.fov_margin = m.number("fov_margin_deg", 0.0, 30.0, 0.0, false) * kDeg;
  c.rate = m.number("rate", 0.0, 1000.0, 30.0, true);
  c.pixel_noise = m.number("pixel_noise", 0.0, 20.0, 1.0, false);
  if (m.has("detector"))
    c.detector = m["detector"].choice({"geometric", "aruco"}) == "aruco" ? DetectorKind::Aruco
                                                                         : DetectorKind::Geometric;
  c.image_noise = m.number("image_noise", 0.0, 50.0, 2.0, false);
  c.blur = m.number("blur", 0.0, 5.0, 0.6, false);
  if (m.has("dropouts")) {
    const Field d = m["dropouts"];
    d.requireSequence(0, 100);
    for (std::size_t i = 0; i < d.size(); ++i) {
      MapReader dm(d.element(i));
      SimCamera::Dropout o;
      o.start = dm.number("start", 0.0, 1e5);
      o.duration = dm.number("duration", 0.0, 1e5, true);
      dm.finish();
      c.dropouts.push_back(o);
    }
  }
  m.finish({"detector", "dropouts"});
  try {
    const Camera check(c.config);
    (void)check;
  } catch (const std::invalid_argument& e) {
    f.fail(e.what());
  }
  return c;
}

inline MarkerConfig readMarker(const Field& f) {
  MapReader m(f);
  MarkerConfig mk;
  mk.name = m["name"].string();
  mk.id = m["id"].integer(0, 49);
  mk.size = m.number("size", 0.0, 5.0, true);
  mk.position = m["position"].vector<3>(-1e4, 1e4);
  if (m.has("normal")) {
    const Field nf = m["normal"];
    const Eigen::Vector3d n = nf.vector<3>(-1e3, 1e3);
    if (n.norm() < 1e-9) nf.fail("must be a non-zero vector");
    mk.R_WM = markerRotationFromNormal(n);
  }
  if (m.has("motion")) {
    MapReader mo(m["motion"]);
    const std::string t = mo["type"].choice({"static", "constant_velocity", "back_and_forth"});
    if (t == "constant_velocity") {
      mk.motion = MarkerMotion::ConstantVelocity;
      mk.velocity = mo["velocity"].vector<3>(-20.0, 20.0);
    } else if (t == "back_and_forth") {
      mk.motion = MarkerMotion::BackAndForth;
      mk.amplitude = mo["amplitude"].vector<3>(-100.0, 100.0);
      mk.period = mo.number("period", 0.0, 1e4, true);
    }
    mo.finish();
  }
  m.finish({"normal", "motion"});
  return mk;
}

template <class T>
int indexByName(const std::vector<T>& v, const Field& f) {
  const std::string s = f.string();
  for (std::size_t i = 0; i < v.size(); ++i)
    if (v[i].name == s) return static_cast<int>(i);
  std::string all;
  for (const T& x : v) all += (all.empty() ? "" : ", ") + x.name;
  f.fail("'" + s + "' is not defined (defined: " + all + ")");
}

inline GtmrWeights readWeights(const Field& f) {
  GtmrWeights w;
  if (!f.node().IsDefined()) return w;
  MapReader m(f);
  auto vec = [&](const char* key, Eigen::Vector3d& out) {
    if (m.has(key))
      out = m[key].vector<3>(0.0, 1e8);
    else
      m.allow(key);
  };
  vec("position", w.position);
  vec("attitude", w.attitude);
  vec("velocity", w.velocity);
  vec("angular_velocity", w.angular_velocity);
  vec("acceleration", w.acceleration);
  vec("angular_acceleration", w.angular_acceleration);
  w.cos_beta = m.number("cos_beta", 0.0, 1e8, w.cos_beta, false);
  w.cos_beta_rate = m.number("cos_beta_rate", 0.0, 1e8, w.cos_beta_rate, false);
  w.input = m.number("input", 0.0, 1e8, w.input, true);
  w.terminal_scale = m.number("terminal_scale", 0.0, 1e8, w.terminal_scale, false);
  m.finish();
  return w;
}

inline ControllerSettings readController(const Field& f) {
  MapReader m(f);
  ControllerSettings c;
  if (m.has("type"))
    c.kind = m["type"].choice({"nmpc", "baseline"}) == "baseline" ? ControllerKind::Baseline
                                                                  : ControllerKind::Nmpc;
  c.horizon = m["horizon"].integer(1, 200);
  c.dt = m.number("dt", 0.0, 1.0, true);
  c.substeps = m.integer("substeps", 1, 20, 1);
  c.rate = m.number("rate", 1.0, 10000.0, 500.0, false);
  c.state_dependent_rates = m.boolean("state_dependent_rates", false);
  c.qp_max_iterations = m.integer("qp_max_iterations", 1, 100000, 200);
  c.qp_time_budget_us = m.number("qp_time_budget_us", 0.0, 1e7, 0.0, false);
  if (m.has("qp_start")) c.qp_start = m["qp_start"].choice({"factored", "hot", "warm", "cold"});
  c.riccati_shortcut = m.boolean("riccati_shortcut", true);
  // 32: Condensing::kRiccatiRows, the most any problem type holds.
  c.riccati_max_rows = m.integer("riccati_max_rows", 0, 32, 32);
  c.riccati_max_changes = m.integer("riccati_max_changes", 0, 1000, 4);
  c.weights = readWeights(m["weights"]);
  m.finish({"type", "state_dependent_rates", "qp_start", "riccati_shortcut", "weights"});
  return c;
}

inline EkfConfig readEkf(const Field& f) {
  EkfConfig e;
  if (!f.node().IsDefined()) return e;
  MapReader m(f);
  if (m.has("covariance")) {
    const std::string c = m["covariance"].choice({"paper", "marginal", "isotropic"});
    e.controller_covariance = c == "paper"      ? EkfCovariance::Paper
                              : c == "marginal" ? EkfCovariance::Marginal
                                                : EkfCovariance::Isotropic;
  }
  e.isotropic_std = m.number("isotropic_std", 0.0, 10.0, 0.02, true);
  e.filter.lost_after = m.number("lost_after", 0.0, 100.0, e.filter.lost_after, true);
  e.filter.gate_nis = m.number("gate_nis", 0.0, 1e9, e.filter.gate_nis, true);
  e.filter.position_noise_density =
      m.number("position_noise_density", 0.0, 100.0, e.filter.position_noise_density, false);
  e.filter.acceleration_noise_density = m.number("acceleration_noise_density", 0.0, 100.0,
                                                 e.filter.acceleration_noise_density, false);
  e.feature_from_truth = m.boolean("feature_from_truth", false);
  m.finish({"covariance", "feature_from_truth"});
  return e;
}

inline ReferenceConfig readReference(const Field& f, const std::vector<MarkerConfig>& markers) {
  MapReader m(f);
  ReferenceConfig r;
  const std::string t = m["type"].choice({"hover", "waypoints", "circle", "track_marker"});
  if (t == "hover") {
    Waypoint w;
    w.p = m["position"].vector<3>(-1e4, 1e4);
    w.rpy = Eigen::Vector3d(0.0, 0.0, m.number("yaw_deg", -360.0, 360.0, 0.0, false) * kDeg);
    r.waypoints.push_back(w);
  } else if (t == "waypoints") {
    const Field wl = m["waypoints"];
    wl.requireSequence(1, 10000);
    for (std::size_t i = 0; i < wl.size(); ++i) {
      MapReader wm(wl.element(i));
      Waypoint w;
      w.t = wm.number("t", 0.0, 1e5);
      w.p = wm["position"].vector<3>(-1e4, 1e4);
      if (wm.has("rpy_deg")) w.rpy = wm["rpy_deg"].vector<3>(-360.0, 360.0) * kDeg;
      wm.finish({"rpy_deg"});
      if (i > 0 && !(w.t > r.waypoints.back().t)) wm["t"].fail("times must increase strictly");
      r.waypoints.push_back(w);
    }
  } else if (t == "circle") {
    r.kind = ReferenceKind::Circle;
    r.center = m["center"].vector<3>(-1e4, 1e4);
    r.radius = m.number("radius", 0.0, 1e3, true);
    r.period = m.number("period", 0.0, 1e4, true);
    r.phase = m.number("phase_deg", -360.0, 360.0, 0.0, false) * kDeg;
    r.yaw = m.number("yaw_deg", -360.0, 360.0, 0.0, false) * kDeg;
  } else {
    r.kind = ReferenceKind::TrackMarker;
    r.marker = indexByName(markers, m["marker"]);
    if (m.has("offset")) r.offset = m["offset"].vector<3>(-100.0, 100.0);
    m.allow("offset");
  }
  m.finish({"yaw_deg", "phase_deg"});
  return r;
}

// parseScenario() without its last guard.
inline Scenario parseScenarioUnguarded(const std::string& yaml_text, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw ScenarioError(file + ":" + std::to_string(e.mark.line + 1) + ": (syntax): " + e.msg,
                        "(syntax)", e.mark.line + 1);
  }
  Scenario s;
  s.source = file;
  const Field top(root, "", &file, 1);
  if (!root.IsDefined() || root.IsNull())
    Field(root, "(root)", &file, 1).fail("the scenario is empty");
  if (!root.IsMap()) Field(root, "(root)", &file, 1).fail("must be a mapping of sections");
  MapReader m(top);
  s.name = m["name"].string();
  s.duration = m.number("duration", 0.0, 3600.0, true);
  s.seed = static_cast<unsigned>(m.integer("seed", 0, 2147483647, 1));
  s.vehicle = readVehicle(m["vehicle"]);
  const int n = static_cast<int>(s.vehicle.rotors.size());
  s.plant = readPlant(m["plant"], n);
  s.wind = readWind(m["wind"]);
  s.estimate = readEstimate(m["estimate"]);
  const Field cams = m["cameras"];
  cams.requireSequence(1, 8);
  for (std::size_t i = 0; i < cams.size(); ++i) {
    s.cameras.push_back(readCamera(cams.element(i)));
    for (std::size_t k = 0; k + 1 < s.cameras.size(); ++k)
      if (s.cameras[k].name == s.cameras.back().name)
        cams.element(i).child("name").fail("duplicate camera name '" + s.cameras.back().name + "'");
  }
  const Field mks = m["markers"];
  mks.requireSequence(1, 50);
  for (std::size_t i = 0; i < mks.size(); ++i) {
    s.markers.push_back(readMarker(mks.element(i)));
    for (std::size_t k = 0; k + 1 < s.markers.size(); ++k) {
      if (s.markers[k].name == s.markers.back().name)
        mks.element(i).child("name").fail("duplicate marker name '" + s.markers.back().name + "'");
      if (s.markers[k].id == s.markers.back().id)
        mks.element(i).child("id").fail("duplicate ArUco id " + std::to_string(s.markers[k].id));
    }
  }
  const Field prs = m["pairs"];
  prs.requireSequence(1, 8);
  for (std::size_t i = 0; i < prs.size(); ++i) {
    MapReader pm(prs.element(i));
    SimPair p;
    p.camera = indexByName(s.cameras, pm["camera"]);
    p.marker = indexByName(s.markers, pm["marker"]);
    p.fov_constraint = pm.boolean("fov_constraint", true);
    pm.finish({"fov_constraint"});
    s.pairs.push_back(p);
  }
  s.ekf = readEkf(m["ekf"]);
  s.controller = readController(m["controller"]);
  if (s.controller.state_dependent_rates != (s.vehicle.limits.rate_kind == RateBoundKind::Motor))
    m["controller"]
        .child("state_dependent_rates")
        .fail(s.vehicle.limits.rate_kind == RateBoundKind::Motor
                  ? "must be true for a vehicle with motor-model rate bounds"
                  : "must be false for a vehicle with constant rate bounds");
  if (s.controller.rate * s.plant.step > 1.0 + 1e-9)
    m["controller"].child("rate").fail(
        "the plant step (plant.step) must not exceed the control period");
  s.reference = readReference(m["reference"], s.markers);
  if (m.has("initial")) {
    MapReader im(m["initial"]);
    s.initial_position = im["position"].vector<3>(-1e4, 1e4);
    if (im.has("rpy_deg")) s.initial_rpy = im["rpy_deg"].vector<3>(-180.0, 180.0) * kDeg;
    im.finish({"rpy_deg"});
  } else if (!s.reference.waypoints.empty()) {
    s.initial_position = s.reference.waypoints.front().p;
    s.initial_rpy = s.reference.waypoints.front().rpy;
  }
  m.finish({"seed", "plant", "wind", "estimate", "ekf", "initial"});
  return s;
}
}  // namespace detail

/// Parses a scenario from YAML text; `file` names it in error messages. Every error is a
/// ScenarioError (a yaml-cpp exception the field readers did not anticipate becomes one too).
inline Scenario parseScenario(const std::string& yaml_text,
                              const std::string& file = "<scenario>") {
  try {
    return detail::parseScenarioUnguarded(yaml_text, file);
  } catch (const YAML::Exception& e) {
    const int line = e.mark.is_null() ? 0 : e.mark.line + 1;
    throw ScenarioError(file + ":" + std::to_string(line) + ": (yaml): " + e.msg, "(yaml)", line);
  }
}

/// Reads and parses a scenario file.
inline Scenario loadScenario(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ScenarioError(path + ": cannot open the scenario file", "(file)", 0);
  std::stringstream ss;
  ss << in.rdbuf();
  return parseScenario(ss.str(), path);
}

}  // namespace pnmpc::sim
