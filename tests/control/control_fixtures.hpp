// Cameras, pairs and random states for the controller tests (fixed seeds).
#pragma once

#include <random>
#include <vector>

#include "pnmpc/control/gtmr_ocp.hpp"
#include "pnmpc/model/presets.hpp"

namespace pnmpc::test {

/// 640x480 pinhole, fx = fy = 400 (half-angles about 38.7 x 31 degrees).
inline CameraIntrinsics vgaIntrinsics() {
  CameraIntrinsics in;
  in.fx = in.fy = 400.0;
  in.cx = 320.0;
  in.cy = 240.0;
  in.width = 640;
  in.height = 480;
  return in;
}

/// Front camera: optical axis along x_B, image x along -y_B, image y along -z_B.
inline CameraConfig frontCamera() {
  CameraConfig c;
  c.intrinsics = vgaIntrinsics();
  c.extrinsics.R_BC << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  c.extrinsics.p_BC = Eigen::Vector3d(0.1, 0.0, 0.0);
  return c;
}

/// Down camera: optical axis along -z_B, image x along -y_B, image y along -x_B.
inline CameraConfig downCamera() {
  CameraConfig c;
  c.intrinsics = vgaIntrinsics();
  c.extrinsics.R_BC << 0, -1, 0, -1, 0, 0, 0, 0, -1;
  c.extrinsics.p_BC = Eigen::Vector3d(0.0, 0.0, -0.05);
  return c;
}

}  // namespace pnmpc::test
