// The few ArUco calls pnmpc needs, on both OpenCV APIs: the contrib module of OpenCV <= 4.6
// (cv::aruco::detectMarkers, drawMarker, Ptr<Dictionary>) and the objdetect one of
// OpenCV >= 4.7 (cv::aruco::ArucoDetector, generateImageMarker, Dictionary by value).
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/core/version.hpp>
#include <vector>

#if CV_VERSION_MAJOR > 4 || (CV_VERSION_MAJOR == 4 && CV_VERSION_MINOR >= 7)
#define PNMPC_OPENCV_ARUCO_DETECTOR 1
#include <opencv2/objdetect/aruco_detector.hpp>
#else
#define PNMPC_OPENCV_ARUCO_DETECTOR 0
#include <opencv2/aruco.hpp>
#endif

namespace pnmpc::detail {

/// A predefined ArUco dictionary (cv::aruco::DICT_4X4_50, ...) in whichever form the
/// installed OpenCV uses.
class ArucoDictionary {
 public:
  explicit ArucoDictionary(int predefined)
      : dict_(cv::aruco::getPredefinedDictionary(predefined)) {}

  /// Number of data bits per side (4 for DICT_4X4_*).
  int markerBits() const {
#if PNMPC_OPENCV_ARUCO_DETECTOR
    return dict_.markerSize;
#else
    return dict_->markerSize;
#endif
  }

  /// Number of markers in the dictionary.
  int size() const {
#if PNMPC_OPENCV_ARUCO_DETECTOR
    return dict_.bytesList.rows;
#else
    return dict_->bytesList.rows;
#endif
  }

  /// The marker image (black border of one cell included), side_px x side_px, CV_8UC1.
  void draw(int id, int side_px, cv::Mat& out) const {
#if PNMPC_OPENCV_ARUCO_DETECTOR
    cv::aruco::generateImageMarker(dict_, id, side_px, out, 1);
#else
    cv::aruco::drawMarker(dict_, id, side_px, out, 1);
#endif
  }

  /// Detects markers; corners in OpenCV order (top-left, top-right, bottom-right, bottom-left).
  /// refinement is a cv::aruco::CornerRefineMethod (CORNER_REFINE_NONE ... _APRILTAG).
  /// window is cornerRefinementWinSize (half-size, pixels) for CORNER_REFINE_SUBPIX.
  void detect(const cv::Mat& image, int refinement, int window,
              std::vector<std::vector<cv::Point2f>>& corners, std::vector<int>& ids) const {
#if PNMPC_OPENCV_ARUCO_DETECTOR
    cv::aruco::DetectorParameters params;
    params.cornerRefinementMethod = refinement;
    params.cornerRefinementWinSize = window;
    const cv::aruco::ArucoDetector detector(dict_, params);
    detector.detectMarkers(image, corners, ids);
#else
    const cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
    params->cornerRefinementMethod = refinement;
    params->cornerRefinementWinSize = window;
    cv::aruco::detectMarkers(image, dict_, corners, ids, params);
#endif
  }

 private:
#if PNMPC_OPENCV_ARUCO_DETECTOR
  cv::aruco::Dictionary dict_;
#else
  cv::Ptr<cv::aruco::Dictionary> dict_;
#endif
};

}  // namespace pnmpc::detail
