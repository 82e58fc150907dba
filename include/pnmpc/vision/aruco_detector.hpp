// ArUco detection (OpenCV) and marker pose + covariance, Sec. IV: the measurement the feature
// EKF fuses. Not for the control loop: detection allocates (it runs at camera rate).
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "pnmpc/perception/camera.hpp"
#include "pnmpc/vision/aruco_compat.hpp"
#include "pnmpc/vision/marker_pose.hpp"

namespace pnmpc {

enum class ArucoCornerRefinement { None, Subpixel, Contour, AprilTag };

struct ArucoDetectorConfig {
  CameraIntrinsics intrinsics;
  int dictionary = cv::aruco::DICT_4X4_50;  ///< a cv::aruco::PREDEFINED_DICTIONARY_NAME
  double marker_size = 0.0;                 ///< m, side of the black square (> 0)
  double pixel_sigma = 1.0;                 ///< corner noise (pixels) for Sigma_M (>= 0)
  /// Corner refinement. Subpixel (cornerSubPix) is robust but pulls L-shaped corners
  /// 0.1-0.3 px into the marker (more with blur, less with a larger window), i.e. it
  /// overestimates the depth by ~0.2%; AprilTag is unbiased on average but gave occasional
  /// gross errors in our renders (docs/perception.md).
  ArucoCornerRefinement corner_refinement = ArucoCornerRefinement::Subpixel;
  int corner_refinement_window = 5;  ///< half-size in pixels, OpenCV's default (>= 1)
};

/// One detected marker: id, corners, pose in the camera frame and both covariances.
struct MarkerDetection {
  int id = -1;
  MarkerPoseStatus status = MarkerPoseStatus::PnpFailed;
  MarkerPoseEstimate pose;
};

/// Invariant: the configuration has been validated; the dictionary is loaded.
class ArucoDetector {
 public:
  /// Throws std::invalid_argument naming the offending field.
  explicit ArucoDetector(const ArucoDetectorConfig& config)
      : config_(validated(config)), dictionary_(config.dictionary) {}

  /// Detects every marker of the dictionary in a CV_8UC1 or CV_8UC3 image and estimates each
  /// pose. Markers whose pose fails are reported with their status (never a NaN pose).
  /// Returns the number of markers with status Ok. An empty or unsupported image gives 0.
  int detect(const cv::Mat& image, std::vector<MarkerDetection>& out) const {
    out.clear();
    if (image.empty() || image.depth() != CV_8U ||
        (image.channels() != 1 && image.channels() != 3)) {
      return 0;
    }
    cv::Mat gray;
    if (image.channels() == 3) {
      cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
    } else {
      gray = image;
    }
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> ids;
    dictionary_.detect(gray, refinementMethod(config_.corner_refinement),
                       config_.corner_refinement_window, corners, ids);
    int good = 0;
    for (std::size_t k = 0; k < ids.size(); ++k) {
      if (corners[k].size() != 4) continue;
      MarkerDetection d;
      d.id = ids[k];
      MarkerCorners c;
      for (int i = 0; i < 4; ++i) {
        c(2 * i) = corners[k][i].x;
        c(2 * i + 1) = corners[k][i].y;
      }
      d.status = estimateMarkerPose(config_.intrinsics, config_.marker_size, c, config_.pixel_sigma,
                                    d.pose);
      good += d.status == MarkerPoseStatus::Ok ? 1 : 0;
      out.push_back(d);
    }
    return good;
  }

  const ArucoDetectorConfig& config() const noexcept { return config_; }

 private:
  static int refinementMethod(ArucoCornerRefinement r) noexcept {
    switch (r) {
      case ArucoCornerRefinement::None:
        return cv::aruco::CORNER_REFINE_NONE;
      case ArucoCornerRefinement::Subpixel:
        return cv::aruco::CORNER_REFINE_SUBPIX;
      case ArucoCornerRefinement::Contour:
        return cv::aruco::CORNER_REFINE_CONTOUR;
      default:
        return cv::aruco::CORNER_REFINE_APRILTAG;
    }
  }

  static ArucoDetectorConfig validated(const ArucoDetectorConfig& c) {
    const Camera check(CameraConfig{c.intrinsics, {}, 0.0, 0.0, 0.0});  // throws on bad K
    (void)check;
    if (!(c.marker_size > 0.0) || !std::isfinite(c.marker_size)) {
      throw std::invalid_argument("ArucoDetectorConfig: marker_size must be finite and > 0 m");
    }
    if (!(c.pixel_sigma >= 0.0) || !std::isfinite(c.pixel_sigma)) {
      throw std::invalid_argument("ArucoDetectorConfig: pixel_sigma must be finite and >= 0 px");
    }
    if (c.corner_refinement_window < 1) {
      throw std::invalid_argument("ArucoDetectorConfig: corner_refinement_window must be >= 1");
    }
    if (c.dictionary < 0 || c.dictionary > cv::aruco::DICT_APRILTAG_36h11) {
      throw std::invalid_argument(
          "ArucoDetectorConfig: dictionary must be a predefined "
          "cv::aruco dictionary (0.." +
          std::to_string(static_cast<int>(cv::aruco::DICT_APRILTAG_36h11)) + ")");
    }
    return c;
  }

  ArucoDetectorConfig config_;
  detail::ArucoDictionary dictionary_;
};

}  // namespace pnmpc
