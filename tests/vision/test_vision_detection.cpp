// The real ArUco detector on images from the synthetic camera.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <vector>

#include "pnmpc/vision/aruco_detector.hpp"
#include "pnmpc/vision/synthetic_camera.hpp"

namespace {

using pnmpc::ArucoDetector;
using pnmpc::MarkerDetection;
using pnmpc::RenderStatus;
using pnmpc::SyntheticCamera;
using pnmpc::SyntheticMarker;

constexpr double kSize = 0.3;

pnmpc::CameraIntrinsics camera() { return {900.0, 900.0, 640.0, 480.0, 1280, 960, {}}; }

SyntheticCamera makeCamera(const pnmpc::CameraIntrinsics& K, unsigned long long seed = 7) {
  pnmpc::SyntheticCameraConfig c;
  c.intrinsics = K;
  c.noise_sigma = 2.0;
  c.blur_sigma = 0.6;
  c.seed = seed;
  return SyntheticCamera(c);
}

ArucoDetector makeDetector(const pnmpc::CameraIntrinsics& K) {
  pnmpc::ArucoDetectorConfig c;
  c.intrinsics = K;
  c.marker_size = kSize;
  c.pixel_sigma = 0.3;
  // A 15 x 15 px window: the markers here are >= 90 px wide (cells >= 15 px), and the larger
  // window halves cornerSubPix's inward pull on L-shaped corners (docs/perception.md).
  c.corner_refinement_window = 7;
  return ArucoDetector(c);
}

/// A marker facing the camera (its z axis towards the camera), turned by yaw about its own
/// vertical axis, at distance d on a ray slightly off the optical axis.
SyntheticMarker facing(double d, double yaw_deg, int id = 3) {
  SyntheticMarker m;
  m.id = id;
  m.size = kSize;
  m.R_CM = (Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
            Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitY()))
               .toRotationMatrix();
  m.t_CM = d * Eigen::Vector3d(0.05, -0.03, 1.0).normalized();
  return m;
}

double angleBetween(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return Eigen::AngleAxisd(A.transpose() * B).angle();
}

TEST(VisionDetection, PoseWithinOneCentimetreAndOneDegreeAtOneToThreeMetres) {
  const pnmpc::CameraIntrinsics K = camera();
  SyntheticCamera cam = makeCamera(K);
  const ArucoDetector det = makeDetector(K);
  for (double d : {1.0, 2.0, 3.0}) {
    for (double yaw : {0.0, 45.0}) {
      const SyntheticMarker m = facing(d, yaw);
      std::vector<RenderStatus> st;
      const cv::Mat img = cam.render({m}, &st);
      ASSERT_EQ(st[0], RenderStatus::Rendered);
      std::vector<MarkerDetection> out;
      ASSERT_EQ(det.detect(img, out), 1) << "d " << d << " yaw " << yaw;
      ASSERT_EQ(out.size(), 1u);
      EXPECT_EQ(out[0].id, m.id);
      const double e_t = (out[0].pose.t_CM - m.t_CM).norm();
      const double e_R = angleBetween(out[0].pose.R_CM, m.R_CM) * 180.0 / M_PI;
      const double sd_t = std::sqrt(out[0].pose.Sigma_marginal.trace());
      std::printf(
          "[ detect ] d %.1f m yaw %2.0f deg: |dt| %.2f mm, rotation %.3f deg, "
          "reprojection rms %.3f px, 1-sigma (marginal, 0.3 px) %.2f mm\n",
          d, yaw, 1e3 * e_t, e_R, out[0].pose.reprojection_rms, 1e3 * sd_t);
      EXPECT_LT(e_t, 0.01);
      EXPECT_LT(e_R, 1.0);
      EXPECT_TRUE(out[0].pose.Sigma_paper.allFinite());
      EXPECT_GT(out[0].pose.Sigma_marginal.trace(), out[0].pose.Sigma_paper.trace());
    }
  }
}

TEST(VisionDetection, MarkerBehindTheCameraOrOutOfViewIsNeitherRenderedNorDetected) {
  const pnmpc::CameraIntrinsics K = camera();
  SyntheticCamera cam = makeCamera(K);
  const ArucoDetector det = makeDetector(K);
  SyntheticMarker behind = facing(2.0, 0.0);
  behind.t_CM.z() = -2.0;
  SyntheticMarker straddling = facing(2.0, 0.0);  // crosses the image plane z = 0
  straddling.t_CM << 0.0, 0.0, 0.05;
  straddling.R_CM = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  SyntheticMarker aside = facing(2.0, 0.0);
  aside.t_CM << 5.0, 0.0, 2.0;  // far outside the horizontal FoV
  std::vector<RenderStatus> st;
  const cv::Mat img = cam.render({behind, straddling, aside}, &st);
  ASSERT_EQ(st.size(), 3u);
  EXPECT_EQ(st[0], RenderStatus::BehindCamera);
  EXPECT_EQ(st[1], RenderStatus::BehindCamera);
  EXPECT_EQ(st[2], RenderStatus::OutOfView);
  std::vector<MarkerDetection> out;
  EXPECT_EQ(det.detect(img, out), 0);
  EXPECT_TRUE(out.empty());
  // The empty scene is background plus noise only.
  cv::Scalar mean, sd;
  cv::meanStdDev(img, mean, sd);
  EXPECT_NEAR(mean[0], 128.0, 1.0);
  EXPECT_LT(sd[0], 3.0);
}

TEST(VisionDetection, HalfOccludedMarkerIsNotDetectedAndTwoMarkersAreBothFound) {
  const pnmpc::CameraIntrinsics K = camera();
  SyntheticCamera cam = makeCamera(K);
  const ArucoDetector det = makeDetector(K);
  SyntheticMarker m = facing(1.5, 0.0);
  m.occlusion = 0.5;
  std::vector<MarkerDetection> out;
  EXPECT_EQ(det.detect(cam.render({m}), out), 0);
  SyntheticMarker a = facing(2.0, 20.0, 1), b = facing(2.5, -30.0, 7);
  a.t_CM.x() -= 0.6;
  b.t_CM.x() += 0.6;
  EXPECT_EQ(det.detect(cam.render({a, b}), out), 2);
  ASSERT_EQ(out.size(), 2u);
  for (const MarkerDetection& d : out) {
    const SyntheticMarker& truth = d.id == 1 ? a : b;
    EXPECT_TRUE(d.id == 1 || d.id == 7);
    EXPECT_LT((d.pose.t_CM - truth.t_CM).norm(), 0.01);
  }
}

TEST(VisionDetection, DistortedCameraIsRenderedAndUndistortedConsistently) {
  pnmpc::CameraIntrinsics K = camera();
  K.distortion = {-0.12, 0.03, 0.0005, -0.0003, 0.0};
  SyntheticCamera cam = makeCamera(K);
  const ArucoDetector det = makeDetector(K);
  SyntheticMarker m = facing(2.0, 30.0);
  m.t_CM << 0.5, 0.3, 2.0;  // off-axis, where distortion matters
  std::vector<MarkerDetection> out;
  ASSERT_EQ(det.detect(cam.render({m}), out), 1);
  EXPECT_LT((out[0].pose.t_CM - m.t_CM).norm(), 0.01);
  EXPECT_LT(angleBetween(out[0].pose.R_CM, m.R_CM) * 180.0 / M_PI, 1.0);
}

TEST(VisionDetection, SameSeedGivesTheSameFrame) {
  const pnmpc::CameraIntrinsics K = camera();
  SyntheticCamera a = makeCamera(K, 11), b = makeCamera(K, 11);
  const cv::Mat ia = a.render({facing(2.0, 10.0)}), ib = b.render({facing(2.0, 10.0)});
  EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0.0);
  const cv::Mat ic = a.render({facing(2.0, 10.0)});  // the noise sequence moves on
  EXPECT_GT(cv::norm(ia, ic, cv::NORM_INF), 0.0);
}

TEST(VisionDetection, DegenerateCornersAndBadImagesGiveAStatusNotNaN) {
  const pnmpc::CameraIntrinsics K = camera();
  pnmpc::MarkerPoseEstimate est;
  pnmpc::MarkerCorners collinear;
  collinear << 100, 100, 200, 100, 300, 100, 400, 100;
  EXPECT_EQ(pnmpc::estimateMarkerPose(K, kSize, collinear, 0.5, est),
            pnmpc::MarkerPoseStatus::DegenerateCorners);
  pnmpc::MarkerCorners same = pnmpc::MarkerCorners::Constant(321.0);
  EXPECT_EQ(pnmpc::estimateMarkerPose(K, kSize, same, 0.5, est),
            pnmpc::MarkerPoseStatus::DegenerateCorners);
  pnmpc::MarkerCorners nan_c = pnmpc::MarkerCorners::Constant(std::nan(""));
  EXPECT_EQ(pnmpc::estimateMarkerPose(K, kSize, nan_c, 0.5, est),
            pnmpc::MarkerPoseStatus::DegenerateCorners);
  EXPECT_TRUE(est.t_CM.allFinite());
  EXPECT_TRUE(est.Sigma_marginal.allFinite());
  const ArucoDetector det = makeDetector(K);
  std::vector<MarkerDetection> out;
  EXPECT_EQ(det.detect(cv::Mat(), out), 0);
  EXPECT_EQ(det.detect(cv::Mat(100, 100, CV_32F, cv::Scalar(0.5)), out), 0);
}

TEST(VisionDetection, BadConfigurationThrowsNamingTheField) {
  pnmpc::ArucoDetectorConfig c;
  c.intrinsics = camera();
  c.marker_size = 0.0;
  try {
    ArucoDetector d(c);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("marker_size"), std::string::npos);
  }
  pnmpc::SyntheticCameraConfig s;
  s.intrinsics = camera();
  s.supersample = 0;
  try {
    SyntheticCamera cam(s);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("supersample"), std::string::npos);
  }
}

}  // namespace
