// Synthetic camera: renders ArUco markers at given poses into a grey image (perspective warp
// of the marker texture, supersampled and area-averaged), then optional lens distortion,
// Gaussian blur and Gaussian pixel noise from a fixed-seed RNG, so that the simulator drives
// the real detector (aruco_detector.hpp).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "pnmpc/perception/camera.hpp"
#include "pnmpc/vision/aruco_compat.hpp"

namespace pnmpc {

struct SyntheticCameraConfig {
  CameraIntrinsics intrinsics;
  int dictionary = cv::aruco::DICT_4X4_50;
  double background = 128.0;    ///< grey level of the empty scene
  double noise_sigma = 2.0;     ///< grey levels, additive Gaussian pixel noise (>= 0)
  double blur_sigma = 0.6;      ///< pixels, Gaussian blur (0: none)
  int supersample = 3;          ///< rendering at supersample x resolution, then area-averaged
  unsigned long long seed = 1;  ///< RNG seed (fixed: same frames for the same calls)
};

/// A marker in the scene, posed in the camera frame. quiet_border is the white margin around
/// the black square, in units of the marker side; occlusion covers that fraction of the marker
/// (from its right edge in the marker frame) with a flat dark occluder.
struct SyntheticMarker {
  int id = 0;
  double size = 0.2;  ///< m, side of the black square
  Eigen::Matrix3d R_CM = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_CM = Eigen::Vector3d(0.0, 0.0, 1.0);
  double quiet_border = 0.25;
  double occlusion = 0.0;
};

enum class RenderStatus { Rendered, BehindCamera, OutOfView, InvalidMarker };

/// Invariant: the configuration is valid; the distortion map (if any) matches the image size.
class SyntheticCamera {
 public:
  /// Throws std::invalid_argument naming the offending field.
  explicit SyntheticCamera(const SyntheticCameraConfig& config)
      : config_(validated(config)), dictionary_(config.dictionary), rng_(config.seed) {
    bool distorted = false;
    for (double d : config_.intrinsics.distortion) distorted = distorted || d != 0.0;
    if (distorted) buildDistortionMap();
  }

  /// Restarts the noise sequence.
  void reseed(unsigned long long seed) { rng_ = cv::RNG(seed); }

  /// Renders the markers into a new CV_8UC1 image; statuses (optional) gets one per marker.
  /// A marker with any corner of its quiet border at depth <= 1 mm is not drawn
  /// (BehindCamera); one whose projection misses the image is OutOfView.
  cv::Mat render(const std::vector<SyntheticMarker>& markers,
                 std::vector<RenderStatus>* statuses = nullptr) {
    const CameraIntrinsics& K = config_.intrinsics;
    const int S = config_.supersample;
    cv::Mat hi(K.height * S, K.width * S, CV_8UC1, cv::Scalar(config_.background));
    if (statuses != nullptr) statuses->clear();
    for (const SyntheticMarker& m : markers) {
      const RenderStatus st = drawMarker(m, hi);
      if (statuses != nullptr) statuses->push_back(st);
    }
    cv::Mat img;
    cv::resize(hi, img, cv::Size(K.width, K.height), 0.0, 0.0, cv::INTER_AREA);
    if (!map_x_.empty()) {
      cv::Mat d;
      cv::remap(img, d, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                cv::Scalar(config_.background));
      img = d;
    }
    if (config_.blur_sigma > 0.0) {
      cv::GaussianBlur(img, img, cv::Size(0, 0), config_.blur_sigma);
    }
    if (config_.noise_sigma > 0.0) {
      cv::Mat f;
      img.convertTo(f, CV_32F);
      cv::Mat n(f.size(), CV_32F);
      rng_.fill(n, cv::RNG::NORMAL, 0.0, config_.noise_sigma);
      f += n;
      f.convertTo(img, CV_8U);  // saturates
    }
    return img;
  }

  const SyntheticCameraConfig& config() const noexcept { return config_; }

 private:
  static SyntheticCameraConfig validated(const SyntheticCameraConfig& c) {
    const Camera check(CameraConfig{c.intrinsics, {}, 0.0, 0.0, 0.0});  // throws on bad K
    (void)check;
    const auto req = [](bool ok, const char* field, const char* rule) {
      if (!ok)
        throw std::invalid_argument(std::string("SyntheticCameraConfig: ") + field + " " + rule);
    };
    req(c.background >= 0.0 && c.background <= 255.0, "background", "must be in [0, 255]");
    req(std::isfinite(c.noise_sigma) && c.noise_sigma >= 0.0, "noise_sigma", "must be >= 0");
    req(std::isfinite(c.blur_sigma) && c.blur_sigma >= 0.0, "blur_sigma", "must be >= 0");
    req(c.supersample >= 1 && c.supersample <= 8, "supersample", "must be in [1, 8]");
    req(c.dictionary >= 0 && c.dictionary <= cv::aruco::DICT_APRILTAG_36h11, "dictionary",
        "must be a predefined cv::aruco dictionary");
    return c;
  }

  // Supersampled pixel coordinate of an image point (pixel centres at integers at both scales).
  cv::Point2f toHiRes(const Eigen::Vector3d& P) const {
    const CameraIntrinsics& K = config_.intrinsics;
    const double S = config_.supersample;
    const double u = K.fx * P.x() / P.z() + K.cx;
    const double v = K.fy * P.y() / P.z() + K.cy;
    return {static_cast<float>(S * (u + 0.5) - 0.5), static_cast<float>(S * (v + 0.5) - 0.5)};
  }

  RenderStatus drawMarker(const SyntheticMarker& m, cv::Mat& hi) const {
    if (!(m.size > 0.0) || !m.R_CM.allFinite() || !m.t_CM.allFinite() || m.id < 0 ||
        m.id >= dictionary_.size() || !(m.quiet_border >= 0.0) || !(m.occlusion >= 0.0) ||
        !(m.occlusion <= 1.0)) {
      return RenderStatus::InvalidMarker;
    }
    // Board (marker + quiet border) corners projected for a board of side L.
    const double corners_xy[4][2] = {{-1, 1}, {1, 1}, {1, -1}, {-1, -1}};
    std::vector<cv::Point2f> dst(4);
    const auto project = [&](double L) {
      for (int i = 0; i < 4; ++i) {
        const Eigen::Vector3d X(0.5 * L * corners_xy[i][0], 0.5 * L * corners_xy[i][1], 0.0);
        const Eigen::Vector3d P = m.R_CM * X + m.t_CM;
        if (!(P.z() > 1e-3)) return false;
        dst[i] = toHiRes(P);
      }
      return true;
    };
    if (!project(m.size * (1.0 + 2.0 * m.quiet_border))) return RenderStatus::BehindCamera;
    float umin = 1e30f, umax = -1e30f, vmin = 1e30f, vmax = -1e30f;
    for (const cv::Point2f& p : dst) {
      umin = std::min(umin, p.x);
      umax = std::max(umax, p.x);
      vmin = std::min(vmin, p.y);
      vmax = std::max(vmax, p.y);
    }
    if (umax < 0.0f || vmax < 0.0f || umin > static_cast<float>(hi.cols) ||
        vmin > static_cast<float>(hi.rows)) {
      return RenderStatus::OutOfView;
    }
    // Texture at about the projected resolution (capped), so the warp neither aliases nor
    // wastes memory: data bits + 2 border cells, plus the quiet border.
    const int cells = dictionary_.markerBits() + 2;
    const double extent = std::max(umax - umin, vmax - vmin);
    const int ppc = std::clamp(
        static_cast<int>(std::ceil(extent / (cells * (1.0 + 2.0 * m.quiet_border)))), 4, 64);
    const int side = cells * ppc;
    cv::Mat marker;
    dictionary_.draw(m.id, side, marker);
    const int q = static_cast<int>(std::lround(m.quiet_border * side));
    cv::Mat tex;
    cv::copyMakeBorder(marker, tex, q, q, q, q, cv::BORDER_CONSTANT, cv::Scalar(255));
    if (m.occlusion > 0.0) {
      const int w = static_cast<int>(std::lround(m.occlusion * side));
      cv::rectangle(tex, cv::Rect(q + side - w, 0, w + q, tex.rows), cv::Scalar(60), cv::FILLED);
    }
    // The texture's outer pixel edges map to the board corners (side from the rounded border).
    project(m.size * static_cast<double>(tex.cols) / side);
    const float n = static_cast<float>(tex.cols);
    const std::vector<cv::Point2f> src = {
        {-0.5f, -0.5f}, {n - 0.5f, -0.5f}, {n - 0.5f, n - 0.5f}, {-0.5f, n - 0.5f}};
    const cv::Mat H = cv::getPerspectiveTransform(src, dst);
    cv::warpPerspective(tex, hi, H, hi.size(), cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
    return RenderStatus::Rendered;
  }

  // For each distorted output pixel, where it comes from in the ideal pinhole image.
  void buildDistortionMap() {
    const CameraIntrinsics& K = config_.intrinsics;
    const cv::Matx33d Kcv(K.fx, 0.0, K.cx, 0.0, K.fy, K.cy, 0.0, 0.0, 1.0);
    const cv::Mat D(1, 5, CV_64F, const_cast<double*>(config_.intrinsics.distortion.data()));
    std::vector<cv::Point2f> px;
    px.reserve(static_cast<std::size_t>(K.width) * K.height);
    for (int v = 0; v < K.height; ++v) {
      for (int u = 0; u < K.width; ++u)
        px.emplace_back(static_cast<float>(u), static_cast<float>(v));
    }
    std::vector<cv::Point2f> ideal;
    cv::undistortPoints(px, ideal, Kcv, D, cv::noArray(), Kcv);
    map_x_.create(K.height, K.width, CV_32F);
    map_y_.create(K.height, K.width, CV_32F);
    for (int v = 0; v < K.height; ++v) {
      for (int u = 0; u < K.width; ++u) {
        const cv::Point2f& p = ideal[static_cast<std::size_t>(v) * K.width + u];
        map_x_.at<float>(v, u) = p.x;
        map_y_.at<float>(v, u) = p.y;
      }
    }
  }

  SyntheticCameraConfig config_;
  detail::ArucoDictionary dictionary_;
  cv::RNG rng_;
  cv::Mat map_x_, map_y_;
};

}  // namespace pnmpc
