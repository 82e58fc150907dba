// The whole measurement chain: the synthetic camera renders the marker seen from a moving
// camera, the real ArUco detector measures it at 30 Hz, and the feature EKF predicts at 500 Hz
// from the (noisy) camera twist, coasting while the marker is out of view.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "pnmpc/perception/feature_ekf.hpp"
#include "pnmpc/vision/aruco_detector.hpp"
#include "pnmpc/vision/synthetic_camera.hpp"

namespace {

struct PipelineStats {
  int frames = 0, in_view = 0, detected = 0, fused = 0, gated = 0, lost_steps = 0;
  double rms_fused = 0.0, nees_fused = 0.0, max_err_coasting = 0.0, corner_median = 0.0;
};

PipelineStats runPipeline(double position_noise_density) {
  const pnmpc::CameraIntrinsics K{600.0, 600.0, 320.0, 240.0, 640, 480, {}};
  const double size = 0.25;
  pnmpc::SyntheticCameraConfig sc;
  sc.intrinsics = K;
  sc.noise_sigma = 2.0;
  sc.blur_sigma = 0.6;
  sc.supersample = 2;
  sc.seed = 5;
  pnmpc::SyntheticCamera cam(sc);
  pnmpc::ArucoDetectorConfig dc;
  dc.intrinsics = K;
  dc.marker_size = size;
  dc.pixel_sigma = 0.3;  // above the ~0.12 px median corner error measured below
  const pnmpc::ArucoDetector det(dc);
  pnmpc::FeatureEkfConfig ec;
  ec.position_noise_density = position_noise_density;
  pnmpc::StaticFeatureEkf ekf(ec);

  // Camera panning +-29 deg about its y axis (period 4 s) while translating, marker
  // 1.5 m ahead: it leaves the 28 deg half-FoV for 0.5-1.3 s per swing.
  const double pan = 0.5;
  const auto vc = [](double t) {
    return Eigen::Vector3d(0.05 * std::sin(1.3 * t), 0.03 * std::cos(0.9 * t), 0.02);
  };
  const auto wc = [pan](double t) {
    return Eigen::Vector3d(0.0, pan * (2.0 * M_PI / 4.0) * std::cos(2.0 * M_PI * t / 4.0), 0.0);
  };
  Eigen::Vector3d p_C = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_WC = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d p_M(0.05, -0.05, 1.5);
  const Eigen::Matrix3d R_WM = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();

  std::mt19937 rng(9);
  std::normal_distribution<double> n01;
  const double sv = 0.03, sw = 0.01, dt = 1.0 / 500.0;
  Eigen::Matrix<double, 6, 6> Sigma_u = Eigen::Matrix<double, 6, 6>::Zero();
  Sigma_u.diagonal() << sv * sv, sv * sv, sv * sv, sw * sw, sw * sw, sw * sw;

  PipelineStats st;
  double err2 = 0.0, nees = 0.0;
  std::vector<double> corner_rms;
  double next_frame = 0.0;
  const int steps = static_cast<int>(8.0 / dt);
  for (int k = 0; k <= steps; ++k) {
    const double t = k * dt;
    const Eigen::Vector3d s_true = R_WC.transpose() * (p_M - p_C);
    if (t + 1e-12 >= next_frame) {
      next_frame += 1.0 / 30.0;
      ++st.frames;
      pnmpc::SyntheticMarker m;
      m.id = 4;
      m.size = size;
      m.R_CM = R_WC.transpose() * R_WM;
      m.t_CM = s_true;
      // Marker (half-width ~50 px) inside the image with the one-cell (~17 px) margin the
      // detector requires (ArucoDetectorConfig::min_border_distance).
      st.in_view += s_true.z() > 0.0 && std::abs(600.0 * s_true.x() / s_true.z()) < 320.0 - 70.0;
      std::vector<pnmpc::MarkerDetection> found;
      det.detect(cam.render({m}), found);
      for (const pnmpc::MarkerDetection& d : found) {
        if (d.status != pnmpc::MarkerPoseStatus::Ok || d.id != m.id) continue;
        ++st.detected;
        pnmpc::MarkerCorners ideal;
        pnmpc::markerCornerProjection(K, size, m.R_CM, m.t_CM, ideal);
        corner_rms.push_back(std::sqrt((d.pose.corners - ideal).squaredNorm() / 8.0));
        const pnmpc::FeatureEkfStatus u = ekf.update(d.pose.t_CM, d.pose.Sigma_marginal);
        st.fused += u == pnmpc::FeatureEkfStatus::Ok || u == pnmpc::FeatureEkfStatus::Initialized;
        st.gated += u == pnmpc::FeatureEkfStatus::RejectedOutlier;
      }
      if (ekf.initialized()) {
        const Eigen::Vector3d e = s_true - ekf.position();
        if (ekf.timeSinceUpdate() < 1e-9) {
          err2 += e.squaredNorm();
          nees += e.dot(ekf.positionCovariance().llt().solve(e));
        } else {
          st.max_err_coasting = std::max(st.max_err_coasting, e.norm());
        }
      }
    }
    const double tm = t + 0.5 * dt;
    Eigen::Vector3d v = vc(tm), w = wc(tm);
    for (int i = 0; i < 3; ++i) {
      v(i) += sv * n01(rng);
      w(i) += sw * n01(rng);
    }
    if (ekf.initialized()) {
      st.lost_steps += ekf.predict(dt, v, w, Sigma_u) == pnmpc::FeatureEkfStatus::Lost;
    }
    // True motion: pose integrated with the noiseless twist (midpoint).
    p_C += R_WC * vc(tm) * dt;
    R_WC = R_WC * pnmpc::detail::expSO3(wc(tm) * dt);
  }
  st.rms_fused = std::sqrt(err2 / st.fused);
  st.nees_fused = nees / st.fused;
  std::nth_element(corner_rms.begin(), corner_rms.begin() + corner_rms.size() / 2,
                   corner_rms.end());
  st.corner_median = corner_rms[corner_rms.size() / 2];
  std::printf(
      "[ pipeline ] q_pos %.0e m^2/s: %d frames, %d with the marker in view, %d "
      "detections (median corner error %.3f px), %d fused, %d gated; error RMS when "
      "fused %.2f mm, mean NEES %.2f; largest error while coasting %.1f mm; %d lost "
      "steps\n",
      position_noise_density, st.frames, st.in_view, st.detected, st.corner_median, st.fused,
      st.gated, 1e3 * st.rms_fused, st.nees_fused, 1e3 * st.max_err_coasting, st.lost_steps);
  return st;
}

TEST(VisionPipeline, DetectorDrivenEkfTracksThroughOutOfViewPeriods) {
  // The detector's corner errors are partly a bias (cornerSubPix), correlated from frame to
  // frame: a filter with q_pos = 0 averages them as if white and becomes overconfident (mean
  // NEES ~15). A small random walk on s (3e-5 m^2/s) keeps it near consistent; both are
  // reported (docs/perception.md has the values for other q_pos).
  const PipelineStats white = runPipeline(0.0);
  const PipelineStats st = runPipeline(3e-5);
  EXPECT_GE(st.detected, st.in_view * 9 / 10);  // the real detector sees what is in view
  EXPECT_LT(st.detected, st.frames * 3 / 4);    // and the marker really leaves the view
  EXPECT_LE(st.gated, st.detected / 20);
  EXPECT_EQ(st.lost_steps, 0);  // out-of-view periods are shorter than lost_after = 1.5 s
  EXPECT_LT(st.rms_fused, 0.005);
  EXPECT_LT(st.max_err_coasting, 0.02);  // the gyro carries the estimate through the gaps
  EXPECT_GT(st.nees_fused, 1.0);
  EXPECT_LT(st.nees_fused, 6.0);
  EXPECT_LT(white.rms_fused, 0.005);
}

}  // namespace
