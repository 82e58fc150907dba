// The closed loop: true plant (plant.hpp) at its fine step, a delayed noisy state estimate, the
// controller at its rate, cameras at theirs detecting the markers (geometric model or the real
// ArUco detector on synthetic images), the feature filters (feature_tracker.hpp) and the
// metrics (metrics.hpp). One row of log.csv per control step (sim_log.hpp).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <deque>
#include <iostream>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "pnmpc/model/gtmr.hpp"
#include "pnmpc/perception/camera.hpp"
#include "pnmpc/perception/feature_kinematics.hpp"
#include "pnmpc/perception/marker_covariance.hpp"
#include "pnmpc/sim/controller_handle.hpp"
#include "pnmpc/sim/feature_tracker.hpp"
#include "pnmpc/sim/hover_thrusts.hpp"
#include "pnmpc/sim/metrics.hpp"
#include "pnmpc/sim/plant.hpp"
#include "pnmpc/sim/reference.hpp"
#include "pnmpc/sim/run_options.hpp"
#include "pnmpc/sim/scenario.hpp"
#include "pnmpc/sim/sim_log.hpp"
#include "pnmpc/vision/aruco_detector.hpp"
#include "pnmpc/vision/synthetic_camera.hpp"

namespace pnmpc::sim {

/// The true plant's parameters: the controller's model with the scenario's mismatch.
inline GtmrParameters truePlantParameters(const Scenario& s) {
  GtmrParameters p = s.vehicle;
  p.mass *= s.plant.mass_scale;
  p.inertia *= s.plant.inertia_scale;
  return p;
}

/// One detection of a pair's marker: the measured feature (marker centre, camera frame) and both
/// covariances of perception/marker_covariance.hpp.
struct Detection {
  bool valid = false;
  Eigen::Vector3d z = Eigen::Vector3d::Zero();
  Eigen::Matrix3d Sigma_paper = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d Sigma_marginal = Eigen::Matrix3d::Identity();
};

/// Invariant: the controller's sizes match the scenario (rotors, pairs); it outlives the
/// simulator.
class Simulator {
 public:
  Simulator(const Scenario& s, ControllerHandle& ctrl) : s_(s), ctrl_(ctrl), rng_(s.seed) {
    n_ = static_cast<int>(s.vehicle.rotors.size());
    if (ctrl.numRotors() != n_)
      throw std::invalid_argument("controller: compiled for " + std::to_string(ctrl.numRotors()) +
                                  " rotors, the vehicle has " + std::to_string(n_));
    if (ctrl.numPairs() != static_cast<int>(s.pairs.size()))
      throw std::invalid_argument("pairs: the controller has " + std::to_string(ctrl.numPairs()));
    eta_ = s.plant.thrust_efficiency.empty() ? std::vector<double>(n_, 1.0)
                                             : s.plant.thrust_efficiency;
    plant_ = std::make_unique<Plant>(truePlantParameters(s), eta_, s.plant.step, s.wind);
    for (const SimCamera& c : s.cameras) {
      cams_.emplace_back(c.config);
      CameraConfig physical = c.config;  // the FoV of the metrics: the lens, without the margin
      physical.fov_margin = 0.0;
      physical_fov_.push_back(Camera(physical).fov());
      next_frame_.push_back(0.0);
      if (c.detector == DetectorKind::Aruco) {
        SyntheticCameraConfig sc;
        sc.intrinsics = c.config.intrinsics;
        sc.noise_sigma = c.image_noise;
        sc.blur_sigma = c.blur;
        sc.seed = s.seed * 7919ull + renderers_.size();
        renderers_.push_back(std::make_unique<SyntheticCamera>(sc));
      } else {
        renderers_.push_back(nullptr);
      }
    }
    for (const SimPair& p : s.pairs) {
      const MarkerConfig& m = s.markers[p.marker];
      trackers_.emplace_back(s.ekf.filter, m.motion != MarkerMotion::Static, s.ekf.isotropic_std);
      if (s.cameras[p.camera].detector == DetectorKind::Aruco) {
        ArucoDetectorConfig dc;
        dc.intrinsics = s.cameras[p.camera].config.intrinsics;
        dc.marker_size = m.size;
        dc.pixel_sigma = s.cameras[p.camera].pixel_noise;
        detectors_.push_back(std::make_unique<ArucoDetector>(dc));
      } else {
        detectors_.push_back(nullptr);
      }
    }
    switch (s.reference.kind) {
      case ReferenceKind::Circle:
        ref_ = std::make_unique<CircleReference>(s.reference.center, s.reference.radius,
                                                 s.reference.period, s.reference.phase,
                                                 s.reference.yaw);
        break;
      case ReferenceKind::TrackMarker:
        track_ = new TrackMarkerReference(s.reference.offset);
        ref_.reset(track_);
        break;
      default:
        ref_ = std::make_unique<WaypointReference>(s.reference.waypoints);
    }
  }

  const Plant& plant() const noexcept { return *plant_; }

  Summary run(const RunOptions& opt = {}) {
    const double Tc = 1.0 / s_.controller.rate;
    const long steps = std::lround(s_.duration / Tc);
    const int P = static_cast<int>(s_.pairs.size());
    const int H = ctrl_.horizon();
    const Quat q0 = quatFromRpy(s_.initial_rpy);
    Eigen::VectorXd x0(13 + n_);
    x0 << s_.initial_position, q0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
        hoverThrusts(plant_->parameters(), eta_, q0);
    plant_->reset(x0);
    // The controller believes its own model: start it at its own hover thrusts.
    Eigen::VectorXd x0c = x0;
    x0c.tail(n_) = hoverThrusts(s_.vehicle, std::vector<double>(n_, 1.0), q0);
    ctrl_.reset(x0c);
    const int delay = static_cast<int>(std::lround(s_.estimate.latency / Tc));
    std::deque<Eigen::VectorXd> history;
    MetricsAccumulator metrics(P);
    SimLog log(opt.csv, n_, P);
    std::vector<Detection> last(P);
    std::normal_distribution<double> N01(0.0, 1.0);
    Eigen::Matrix<double, 12, 12> P_x = Eigen::Matrix<double, 12, 12>::Zero();
    const EstimateNoise& en = s_.estimate;
    P_x.diagonal() << Eigen::Vector3d::Constant(en.position * en.position + 1e-8),
        Eigen::Vector3d::Constant(en.attitude * en.attitude + 1e-8),
        Eigen::Vector3d::Constant(en.velocity * en.velocity + 1e-6),
        Eigen::Vector3d::Constant(en.angular_velocity * en.angular_velocity + 1e-6);
    const auto wall0 = std::chrono::steady_clock::now();
    int last_pct = -1;
    for (long k = 0; k < steps; ++k) {
      const double t = k * Tc;
      const Eigen::VectorXd& xt = plant_->state();
      // State estimate: delayed by `latency`, with Gaussian noise.
      history.push_back(xt);
      while (static_cast<int>(history.size()) > delay + 1) history.pop_front();
      Eigen::VectorXd xe = history.front();
      addNoise(xe, N01);
      const Eigen::Matrix3d R_e = quatToRotation(xe.segment<4>(3));
      // Feature filters: predict with the estimated camera twist, update on new frames.
      std::vector<bool> fresh(P, false);
      for (int j = 0; j < P; ++j) {
        const CameraExtrinsics& ext = s_.cameras[s_.pairs[j].camera].config.extrinsics;
        Eigen::Vector3d v_c, w_c;
        cameraTwist(ext, R_e, xe.segment<3>(7), xe.segment<3>(10), v_c, w_c);
        Eigen::Matrix<double, 6, 6> Su;
        cameraTwistCovariance(ext, R_e, xe.segment<3>(7), xe.segment<3>(10), P_x, Su);
        trackers_[j].predict(Tc, v_c, w_c, Su);
      }
      for (std::size_t c = 0; c < cams_.size(); ++c) {
        if (t + 1e-12 < next_frame_[c]) continue;
        next_frame_[c] += 1.0 / s_.cameras[c].rate;
        if (s_.cameras[c].droppedAt(t)) continue;  // camera fault: no frame
        for (int j = 0; j < P; ++j) {
          if (s_.pairs[j].camera != static_cast<int>(c)) continue;
          last[j] = detect(j, t, xt);
          fresh[j] = true;
          if (last[j].valid)
            trackers_[j].update(last[j].z, last[j].Sigma_paper, last[j].Sigma_marginal);
        }
      }
      // References over the horizon.
      if (track_ != nullptr) updateTrackTarget(t, xe);
      for (int i = 0; i <= H; ++i) ctrl_.setReference(i, ref_->sample(t + i * ctrl_.dt()));
      const ReferenceSample r0 = ref_->sample(t);
      // Features to the controller.
      const FilterVariant fv = controllerVariant();
      std::vector<Eigen::Vector3d> s_true(P), s_est(P);
      std::vector<bool> active(P);
      for (int j = 0; j < P; ++j) {
        const SimPair& pr = s_.pairs[j];
        const MarkerConfig& m = s_.markers[pr.marker];
        const CameraExtrinsics& ext = s_.cameras[pr.camera].config.extrinsics;
        const Eigen::Matrix3d R_t = quatToRotation(xt.segment<4>(3));
        s_true[j] = featureInCamera(ext, xt.segment<3>(0), R_t, m.positionAt(t));
        if (s_.ekf.feature_from_truth) {
          active[j] = true;
          ctrl_.setFeatureWorld(j, m.positionAt(t), m.velocityAt(t));
          s_est[j] = s_true[j];
        } else {
          active[j] = trackers_[j].tracking(fv);
          s_est[j] = trackers_[j].position(fv);
          if (active[j]) {
            const Eigen::Vector3d v_w = R_e * ext.R_BC * trackers_[j].velocity(fv);
            ctrl_.setFeatureFromCamera(j, s_est[j], xe, v_w);
          }
        }
        ctrl_.setPairActive(j, active[j]);
      }
      const StepReport rep = ctrl_.step(xe);
      const Eigen::VectorXd u = ctrl_.command();
      // Metrics from the true geometry.
      StepRecord rec;
      rec.position_error = (xt.segment<3>(0) - r0.p).norm();
      rec.solve_time_us = rep.solve_time_us;
      rec.failure = rep.failure;
      rec.softened = rep.softened;
      rec.recovering = rep.recovering;
      rec.kind = rep.kind;
      rec.decline = rep.decline;
      std::vector<PairLog> pl(P);
      for (int j = 0; j < P; ++j) {
        const SimPair& pr = s_.pairs[j];
        const FieldOfView& fov = physical_fov_[pr.camera];
        PairRecord p;
        p.fov_violation = fov.violation(s_true[j]);
        if (p.fov_violation <= 0.0) {
          p.reproj_paper = reprojection(j, FilterVariant::Paper, s_true[j]);
          p.reproj_isotropic = reprojection(j, FilterVariant::Isotropic, s_true[j]);
          p.reproj_marginal = reprojection(j, FilterVariant::Marginal, s_true[j]);
        }
        rec.pairs.push_back(p);
        PairLog& L = pl[j];
        L.s_true = s_true[j];
        L.s_est = s_est[j];
        L.active = active[j];
        L.measured = fresh[j] && last[j].valid;
        L.s_meas = last[j].z;
        L.fov_violation = p.fov_violation;
        L.c_beta = s_true[j].z() / s_true[j].norm();
        L.c_beta_min = 1.0 / std::sqrt(1.0 + fov.tanHalfAngleH() * fov.tanHalfAngleH() +
                                       fov.tanHalfAngleV() * fov.tanHalfAngleV());
        L.reproj_paper = p.reproj_paper;
        L.marker_world = s_.markers[pr.marker].positionAt(t);
        const Eigen::Matrix3d& R_BC = s_.cameras[pr.camera].config.extrinsics.R_BC;
        const Eigen::Vector3d& p_BC = s_.cameras[pr.camera].config.extrinsics.p_BC;
        L.marker_est_world = xe.segment<3>(0) + R_e * (R_BC * s_est[j] + p_BC);
      }
      metrics.add(rec);
      StepLog sl;
      sl.t = t;
      sl.x = xt;
      sl.x_est = xe;
      sl.ref = r0;
      sl.u = u;
      sl.u_lo.resize(n_);
      sl.u_hi.resize(n_);
      for (int i = 0; i < n_; ++i) plant_->rateBounds(i, xt(13 + i), sl.u_lo(i), sl.u_hi(i));
      sl.report = rep;
      log.write(sl, pl);
      plant_->advance(u, Tc);
      if (opt.progress) {
        const int pct = static_cast<int>(100 * (k + 1) / steps);
        if (pct / 10 != last_pct / 10) {
          const double el =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
          std::cerr << "\r[pnmpc-sim] " << s_.name << ": " << pct << "% (t = " << t + Tc << " s, "
                    << el << " s wall)" << std::flush;
          last_pct = pct;
        }
      }
    }
    if (opt.progress) std::cerr << "\n";
    const ActuatorViolation& v = plant_->violation();
    return metrics.summary(v.thrust, v.rate, v.thrust_steps, v.rate_steps);
  }

 private:
  FilterVariant controllerVariant() const noexcept {
    switch (s_.ekf.controller_covariance) {
      case EkfCovariance::Isotropic:
        return FilterVariant::Isotropic;
      case EkfCovariance::Marginal:
        return FilterVariant::Marginal;
      default:
        return FilterVariant::Paper;
    }
  }

  void addNoise(Eigen::VectorXd& x, std::normal_distribution<double>& N01) {
    const EstimateNoise& e = s_.estimate;
    auto g3 = [&](double sd) {
      return Eigen::Vector3d(sd * N01(rng_), sd * N01(rng_), sd * N01(rng_));
    };
    if (e.position > 0.0) x.segment<3>(0) += g3(e.position);
    if (e.attitude > 0.0) x.segment<4>(3) = quatMultiply(x.segment<4>(3), quatExp(g3(e.attitude)));
    if (e.velocity > 0.0) x.segment<3>(7) += g3(e.velocity);
    if (e.angular_velocity > 0.0) x.segment<3>(10) += g3(e.angular_velocity);
    if (e.thrust > 0.0)
      for (int i = 0; i < n_; ++i) x(13 + i) += e.thrust * N01(rng_);
  }

  // Pixel error of a filter's estimate against the true feature (NaN when not tracking).
  double reprojection(int j, FilterVariant v, const Eigen::Vector3d& s_true) const {
    if (!trackers_[j].tracking(v)) return std::numeric_limits<double>::quiet_NaN();
    const Camera& cam = cams_[s_.pairs[j].camera];
    Eigen::Vector2d a, b;
    if (cam.project(trackers_[j].position(v), a) != ProjectionStatus::Ok ||
        cam.project(s_true, b) != ProjectionStatus::Ok)
      return std::numeric_limits<double>::quiet_NaN();
    return (a - b).norm();
  }

  // "Track the moving marker": the target is the EKF's world estimate of the followed marker.
  void updateTrackTarget(double t, const Eigen::VectorXd& xe) {
    const Eigen::Matrix3d R_e = quatToRotation(xe.segment<4>(3));
    const double yaw = yawOf(xe.segment<4>(3));
    for (std::size_t j = 0; j < s_.pairs.size(); ++j) {
      if (s_.pairs[j].marker != s_.reference.marker) continue;
      const FilterVariant fv = controllerVariant();
      if (!trackers_[j].tracking(fv)) continue;
      const CameraExtrinsics& ext = s_.cameras[s_.pairs[j].camera].config.extrinsics;
      const Eigen::Vector3d pw =
          xe.segment<3>(0) + R_e * (ext.R_BC * trackers_[j].position(fv) + ext.p_BC);
      const Eigen::Vector3d vw = R_e * ext.R_BC * trackers_[j].velocity(fv);
      track_->setTarget(t, pw, vw, yaw);
      return;
    }
    if (!track_->hasTarget())  // not seen yet: hold the start
      track_->setTarget(t, xe.segment<3>(0) - s_.reference.offset, Eigen::Vector3d::Zero(), yaw);
    else
      track_->setTarget(t, track_->sample(t).p - s_.reference.offset, Eigen::Vector3d::Zero(), yaw);
  }

  // A camera frame for pair j at time t from the true state xt.
  Detection detect(int j, double t, const Eigen::VectorXd& xt) {
    const SimPair& pr = s_.pairs[j];
    const SimCamera& sc = s_.cameras[pr.camera];
    const MarkerConfig& m = s_.markers[pr.marker];
    const CameraExtrinsics& ext = sc.config.extrinsics;
    const Eigen::Vector3d p = xt.segment<3>(0);
    const Eigen::Matrix3d R = quatToRotation(xt.segment<4>(3));
    Detection d;
    if (sc.detector == DetectorKind::Aruco) {
      std::vector<SyntheticMarker> scene;
      for (const MarkerConfig& mk : s_.markers) {
        SyntheticMarker sm;
        sm.id = mk.id;
        sm.size = mk.size;
        markerPoseInCamera(ext, p, R, mk.positionAt(t), mk.R_WM, sm.R_CM, sm.t_CM);
        if (sm.t_CM.z() > 0.05 && sm.R_CM.col(2).dot(sm.t_CM) < 0.0) scene.push_back(sm);
      }
      const cv::Mat img = renderers_[pr.camera]->render(scene);
      std::vector<MarkerDetection> found;
      detectors_[j]->detect(img, found);
      for (const MarkerDetection& f : found) {
        if (f.id != m.id || f.status != MarkerPoseStatus::Ok) continue;
        d.valid = true;
        d.z = f.pose.t_CM;
        d.Sigma_paper = f.pose.Sigma_paper;
        d.Sigma_marginal = f.pose.Sigma_marginal;
      }
      return d;
    }
    // Geometric model: the marker is detected when all four corners are in the image and it faces
    // the camera; the measurement is the true centre plus Gaussian noise with the full-marginal
    // covariance, the first-order distribution of the PnP translation for corner noise sigma.
    Eigen::Matrix3d R_CM;
    Eigen::Vector3d t_CM;
    markerPoseInCamera(ext, p, R, m.positionAt(t), m.R_WM, R_CM, t_CM);
    if (!(t_CM.z() > 0.05) || !(R_CM.col(2).dot(t_CM) < 0.0)) return d;
    const Camera& cam = cams_[pr.camera];
    for (int i = 0; i < 4; ++i) {
      Eigen::Vector2d px;
      if (cam.project(R_CM * markerCorner(m.size, i) + t_CM, px) != ProjectionStatus::Ok ||
          !cam.inImage(px))
        return d;
    }
    const double sigma = std::max(sc.pixel_noise, 1e-3);
    if (markerCovariance(sc.config.intrinsics, m.size, R_CM, t_CM, sigma,
                         MarkerCovarianceModel::Paper,
                         d.Sigma_paper) != MarkerCovarianceStatus::Ok ||
        markerCovariance(sc.config.intrinsics, m.size, R_CM, t_CM, sigma,
                         MarkerCovarianceModel::FullMarginal,
                         d.Sigma_marginal) != MarkerCovarianceStatus::Ok)
      return d;
    const Eigen::Matrix3d L = d.Sigma_marginal.llt().matrixL();
    std::normal_distribution<double> N01(0.0, 1.0);
    d.z = t_CM + L * Eigen::Vector3d(N01(rng_), N01(rng_), N01(rng_));
    d.valid = true;
    return d;
  }

  const Scenario& s_;
  ControllerHandle& ctrl_;
  std::mt19937_64 rng_;
  int n_ = 0;
  std::vector<double> eta_;
  std::unique_ptr<Plant> plant_;
  std::vector<Camera> cams_;
  std::vector<FieldOfView> physical_fov_;
  std::vector<double> next_frame_;
  std::vector<std::unique_ptr<SyntheticCamera>> renderers_;
  std::vector<std::unique_ptr<ArucoDetector>> detectors_;
  std::vector<FeatureTracker> trackers_;
  std::unique_ptr<Reference> ref_;
  TrackMarkerReference* track_ = nullptr;  // owned by ref_ in the track-marker mode
};

}  // namespace pnmpc::sim
