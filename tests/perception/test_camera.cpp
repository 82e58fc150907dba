#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "perception/fd.hpp"
#include "pnmpc/perception/camera.hpp"

namespace {

using pnmpc::Camera;
using pnmpc::CameraConfig;

CameraConfig vgaConfig() {
  CameraConfig c;
  c.intrinsics = {600.0, 610.0, 320.0, 240.0, 640, 480, {}};
  return c;
}

std::string throwMessage(const CameraConfig& c) {
  try {
    Camera cam(c);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(Camera, FovHalfAnglesFromImageAndFocalLengths) {
  const Camera cam(vgaConfig());
  EXPECT_NEAR(cam.fov().tanHalfAngleH(), 320.0 / 600.0, 1e-12);
  EXPECT_NEAR(cam.fov().tanHalfAngleV(), 240.0 / 610.0, 1e-12);
}

TEST(Camera, OffCentrePrincipalPointUsesTighterSide) {
  CameraConfig c = vgaConfig();
  c.intrinsics.cx = 300.0;  // 300 px to the left edge, 340 to the right
  c.intrinsics.cy = 260.0;  // 260 px to the top, 220 to the bottom
  const Camera cam(c);
  EXPECT_NEAR(cam.fov().tanHalfAngleH(), 300.0 / 600.0, 1e-12);
  EXPECT_NEAR(cam.fov().tanHalfAngleV(), 220.0 / 610.0, 1e-12);
}

TEST(Camera, GivenHalfAnglesAndMarginAreApplied) {
  CameraConfig c = vgaConfig();
  c.fov_half_angle_h = 0.6;
  c.fov_half_angle_v = 0.5;
  c.fov_margin = 0.1;
  const Camera cam(c);
  EXPECT_NEAR(cam.fov().halfAngleH(), 0.5, 1e-12);
  EXPECT_NEAR(cam.fov().halfAngleV(), 0.4, 1e-12);
}

TEST(Camera, BadConfigurationThrowsNamingTheField) {
  CameraConfig c = vgaConfig();
  c.intrinsics.fx = -1.0;
  EXPECT_NE(throwMessage(c).find("intrinsics.fx"), std::string::npos);
  c = vgaConfig();
  c.intrinsics.cy = 500.0;
  EXPECT_NE(throwMessage(c).find("intrinsics.cy"), std::string::npos);
  c = vgaConfig();
  c.intrinsics.width = 0;
  EXPECT_NE(throwMessage(c).find("intrinsics.width"), std::string::npos);
  c = vgaConfig();
  c.extrinsics.R_BC(0, 0) = 2.0;
  EXPECT_NE(throwMessage(c).find("extrinsics.R_BC"), std::string::npos);
  c = vgaConfig();
  c.fov_margin = 1.0;  // larger than both half-angles
  EXPECT_NE(throwMessage(c).find("fov_margin"), std::string::npos);
  c = vgaConfig();
  c.fov_half_angle_h = 2.0;
  EXPECT_NE(throwMessage(c).find("fov_half_angle_h"), std::string::npos);
  c = vgaConfig();
  c.intrinsics.distortion[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(throwMessage(c).find("intrinsics.distortion"), std::string::npos);
}

TEST(Camera, ProjectionMatchesPinholeAndJacobianMatchesCentralDifferences) {
  const Camera cam(vgaConfig());
  const Eigen::Vector3d s(0.3, -0.2, 2.5);
  Eigen::Vector2d px;
  Camera::Matrix23 J;
  ASSERT_EQ(cam.project(s, px, &J), pnmpc::ProjectionStatus::Ok);
  EXPECT_NEAR(px.x(), 600.0 * 0.3 / 2.5 + 320.0, 1e-12);
  EXPECT_NEAR(px.y(), 610.0 * -0.2 / 2.5 + 240.0, 1e-12);
  const auto f = [&](const Eigen::Vector3d& x) {
    Eigen::Vector2d out;
    cam.project(x, out);
    return out;
  };
  const Camera::Matrix23 Jfd = pnmpc::test::centralDifference<2, 3>(f, s);
  EXPECT_LT(pnmpc::test::relativeError(J, Jfd), 1e-6);
}

TEST(Camera, ProjectionBehindCameraOrNaNIsAStatus) {
  const Camera cam(vgaConfig());
  Eigen::Vector2d px(7.0, 7.0);
  EXPECT_EQ(cam.project(Eigen::Vector3d(0.0, 0.0, -1.0), px),
            pnmpc::ProjectionStatus::BehindCamera);
  EXPECT_EQ(cam.project(Eigen::Vector3d(0.0, std::nan(""), 1.0), px),
            pnmpc::ProjectionStatus::NonFinite);
  EXPECT_EQ(px, Eigen::Vector2d(7.0, 7.0));
}

TEST(FieldOfView, RowsAgreeWithTheAngularTestAndJacobianIsExact) {
  const Camera cam(vgaConfig());
  const pnmpc::FieldOfView& fov = cam.fov();
  const Eigen::Vector3d inside(0.5, 0.3, 2.0), outside_h(1.2, 0.0, 2.0), behind(0.0, 0.0, -1.0);
  pnmpc::FieldOfView::Rows r;
  pnmpc::FieldOfView::RowsJacobian J;
  fov.rows(inside, r, &J);
  EXPECT_LE(r.maxCoeff(), 0.0);
  EXPECT_TRUE(cam.isVisible(inside));
  fov.rows(outside_h, r);
  EXPECT_GT(r(0), 0.0);
  EXPECT_FALSE(cam.isVisible(outside_h));
  fov.rows(behind, r);
  EXPECT_GT(r.maxCoeff(), 0.0);  // the multiplied form also excludes points behind
  EXPECT_FALSE(cam.isVisible(behind));
  // A point inside the FoV projects inside the image (half-angles come from the image).
  Eigen::Vector2d px;
  ASSERT_EQ(cam.project(inside, px), pnmpc::ProjectionStatus::Ok);
  EXPECT_TRUE(cam.inImage(px));
  const auto f = [&](const Eigen::Vector3d& x) {
    pnmpc::FieldOfView::Rows out;
    fov.rows(x, out);
    return out;
  };
  const Eigen::Matrix<double, 4, 3> Jfd = pnmpc::test::centralDifference<4, 3>(f, inside);
  EXPECT_LT(pnmpc::test::relativeError(J, Jfd), 1e-6);
}

}  // namespace
