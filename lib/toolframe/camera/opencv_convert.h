// Internal to the camera module's .cpp files: Eigen <-> OpenCV conversions for calibration data.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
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

}  // namespace toolframe::camera::internal
