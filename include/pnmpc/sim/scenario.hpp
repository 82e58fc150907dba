// A closed-loop simulation scenario: everything pnmpc-sim reads from a YAML file
// (scenario_yaml.hpp parses it; docs/scenarios.md documents every field).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "pnmpc/control/gtmr_ocp.hpp"
#include "pnmpc/model/gtmr.hpp"
#include "pnmpc/perception/camera.hpp"
#include "pnmpc/perception/feature_ekf.hpp"
#include "pnmpc/sim/marker.hpp"
#include "pnmpc/sim/plant.hpp"
#include "pnmpc/sim/reference.hpp"

namespace pnmpc::sim {

enum class DetectorKind { Geometric, Aruco };
enum class ControllerKind { Nmpc, Baseline };
enum class ReferenceKind { Waypoints, Circle, TrackMarker };
/// Which marker covariance feeds the EKF whose estimate the controller uses.
enum class EkfCovariance { Paper, Marginal, Isotropic };

struct SimCamera {
  std::string name;
  CameraConfig config;
  double rate = 30.0;        ///< frames per second
  double pixel_noise = 1.0;  ///< corner noise sigma [px] (geometric) / covariance sigma (aruco)
  DetectorKind detector = DetectorKind::Geometric;
  double image_noise = 2.0;  ///< aruco: grey-level noise of the synthetic image
  double blur = 0.6;         ///< aruco: Gaussian blur sigma [px]
  struct Dropout {
    double start = 0.0;     ///< [s]
    double duration = 0.0;  ///< [s]
  };
  std::vector<Dropout> dropouts;  ///< intervals without frames (camera fault)
  bool droppedAt(double t) const noexcept {
    for (const Dropout& d : dropouts)
      if (t >= d.start && t < d.start + d.duration) return true;
    return false;
  }
};

struct SimPair {
  int camera = 0;
  int marker = 0;
  bool fov_constraint = true;
};

struct EstimateNoise {
  double position = 0.0;          ///< std [m]
  double attitude = 0.0;          ///< std [rad], rotation vector
  double velocity = 0.0;          ///< std [m/s]
  double angular_velocity = 0.0;  ///< std [rad/s]
  double thrust = 0.0;            ///< std [N]
  double latency = 0.0;           ///< [s], rounded to control periods
};

struct ReferenceConfig {
  ReferenceKind kind = ReferenceKind::Waypoints;
  std::vector<Waypoint> waypoints;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius = 1.0, period = 10.0, phase = 0.0, yaw = 0.0;
  int marker = 0;  ///< TrackMarker: index of the marker to follow
  Eigen::Vector3d offset = Eigen::Vector3d(0.0, 0.0, 1.0);
};

struct EkfConfig {
  EkfCovariance controller_covariance = EkfCovariance::Paper;
  double isotropic_std = 0.02;  ///< [m], the constant covariance of the comparison filter
  FeatureEkfConfig filter;
  bool feature_from_truth = false;  ///< debugging: hand the controller the true feature
};

struct ControllerSettings {
  ControllerKind kind = ControllerKind::Nmpc;
  int horizon = 20;
  double dt = 0.05;
  int substeps = 1;
  double rate = 500.0;  ///< control steps per second of simulated time
  bool state_dependent_rates = false;
  int qp_max_iterations = 200;
  double qp_time_budget_us = 0.0;
  /// RtiSettings::qp_start (core/rti.hpp) by name: "factored" (the default), "hot", "warm" or
  /// "cold"; the parser accepts only these.
  std::string qp_start = "factored";
  /// RtiSettings::riccati_shortcut: the Riccati step after a step of the hard QP (core/rti.hpp).
  bool riccati_shortcut = true;
  /// RtiSettings::riccati_max_rows: the most working-set entries a Riccati step holds (0-32).
  int riccati_max_rows = 32;
  /// RtiSettings::riccati_max_changes: working-set changes a Riccati step may make (>= 0).
  int riccati_max_changes = 4;
  GtmrWeights weights;
};

struct PlantMismatch {
  double mass_scale = 1.0;
  double inertia_scale = 1.0;
  std::vector<double> thrust_efficiency;  ///< per rotor; empty means all 1
  double step = 0.001;                    ///< RK4 step of the true plant [s]
};

struct Scenario {
  std::string name;
  std::string source;  ///< file it was read from
  double duration = 10.0;
  unsigned seed = 1;
  GtmrParameters vehicle;  ///< the controller's model
  PlantMismatch plant;
  WindConfig wind;
  EstimateNoise estimate;
  std::vector<SimCamera> cameras;
  std::vector<MarkerConfig> markers;
  std::vector<SimPair> pairs;
  EkfConfig ekf;
  ControllerSettings controller;
  ReferenceConfig reference;
  Eigen::Vector3d initial_position = Eigen::Vector3d::Zero();
  Eigen::Vector3d initial_rpy = Eigen::Vector3d::Zero();
};

}  // namespace pnmpc::sim
