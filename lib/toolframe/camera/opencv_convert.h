// Internal to the camera module's .cpp files: Eigen <-> OpenCV conversions for calibration data,
// and OpenCV messages made fit for one-line errors.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <string>
#include <vector>

namespace toolframe::camera::internal {

// A CV_64F copy of an Eigen matrix (cv::eigen2cv).
inline cv::Mat ToCv(const Eigen::MatrixXd& m) {
  cv::Mat out;
  cv::eigen2cv(m, out);
  return out;
}

// OpenCV's distortion row vector; an empty model is written as five zeros (k1 k2 p1 p2 k3).
inline cv::Mat DistortionToCv(const std::vector<double>& distortion) {
  if (distortion.empty()) return cv::Mat::zeros(1, 5, CV_64F);
  return cv::Mat(distortion, /*copyData=*/true).reshape(1, 1);
}

// An OpenCV message on one line: line breaks and tabs become spaces, runs of spaces collapse.
inline std::string OneLine(const std::string& text) {
  std::string out;
  bool space = false;
  for (char c : text) {
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
    if (c == ' ') {
      if (!space && !out.empty()) out += ' ';
      space = true;
    } else {
      out += c;
      space = false;
    }
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

}  // namespace toolframe::camera::internal
