#include "toolframe/camera/rectify.h"

#include <Eigen/Core>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

#include "toolframe/camera/opencv_convert.h"

namespace toolframe::camera {
namespace {
using internal::DistortionToCv;
using internal::OneLine;
using internal::ToCv;

Eigen::Matrix3d ToEigen3(const cv::Mat& m) {
  Eigen::Matrix3d out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out(r, c) = m.at<double>(r, c);
  }
  return out;
}

// A distortion-free camera of the given size from the left 3x3 block of a projection matrix.
PinholeCamera FromProjection(const cv::Mat& p, int width, int height) {
  PinholeCamera camera;
  camera.width_px = width;
  camera.height_px = height;
  camera.fx_px = p.at<double>(0, 0);
  camera.fy_px = p.at<double>(1, 1);
  camera.cx_px = p.at<double>(0, 2);
  camera.cy_px = p.at<double>(1, 2);
  return camera;
}

// Q for the rectified pair: [X Y Z W] = Q [u v d 1], (X, Y, Z) / W in rectified_left. With
// B = baseline, o = disparity offset: W = (d - o) / B, X / W = (u - cx) B / (d - o),
// Y / W = (v - cy) (fx / fy) B / (d - o), Z / W = fx B / (d - o).
Eigen::Matrix4d DisparityToDepth(const RectifiedStereo& s) {
  const double aspect = s.left.fx_px / s.left.fy_px;
  Eigen::Matrix4d q;
  q << 1, 0, 0, -s.left.cx_px,               //
      0, aspect, 0, -s.left.cy_px * aspect,  //
      0, 0, 0, s.focal_px,                   //
      0, 0, 1.0 / s.baseline_m, -s.disparity_offset_px / s.baseline_m;
  return q;
}

struct Rectification {
  RectifiedStereo geometry;
  cv::Mat r1, r2, p1, p2;  // empty for an already-rectified calibration
};

Rectification Compute(const StereoCalibration& calibration, double alpha) {
  if (const std::optional<std::string> reason = calibration.Check()) {
    throw std::invalid_argument("cannot rectify an invalid stereo calibration: " + *reason);
  }
  if (!(alpha >= 0.0 && alpha <= 1.0)) {
    throw std::invalid_argument("rectification alpha " + std::to_string(alpha) +
                                " is not in [0, 1]");
  }
  Rectification out;
  RectifiedStereo& s = out.geometry;
  s.left_raw = calibration.left;
  s.right_raw = calibration.right;
  const int width = calibration.left.width_px;
  const int height = calibration.left.height_px;

  if (calibration.rectified) {
    s.left = calibration.left;
    s.right = calibration.right;
    s.left.distortion.clear();
    s.right.distortion.clear();
    s.baseline_m = -calibration.right_from_left.translation.x();
    s.focal_px = s.left.fx_px;
    s.disparity_offset_px = s.left.cx_px - s.right.cx_px;
    s.Q = DisparityToDepth(s);
    return out;
  }

  const cv::Size size(width, height);
  const cv::Mat k1 = ToCv(calibration.left.K());
  const cv::Mat k2 = ToCv(calibration.right.K());
  const cv::Mat d1 = DistortionToCv(calibration.left.distortion);
  const cv::Mat d2 = DistortionToCv(calibration.right.distortion);
  const cv::Mat r = ToCv(calibration.right_from_left.RotationMatrix());
  const cv::Mat t = ToCv(calibration.right_from_left.translation);
  cv::Mat q;
  try {
    cv::stereoRectify(k1, d1, k2, d2, size, r, t, out.r1, out.r2, out.p1, out.p2, q,
                      cv::CALIB_ZERO_DISPARITY, alpha, size);
  } catch (const cv::Exception& e) {
    throw std::invalid_argument("cv::stereoRectify failed: " + OneLine(e.what()));
  }
  s.left = FromProjection(out.p1, width, height);
  s.right = FromProjection(out.p2, width, height);
  s.rectified_left_from_left = ToEigen3(out.r1);
  s.rectified_right_from_right = ToEigen3(out.r2);
  s.focal_px = out.p1.at<double>(0, 0);
  // P2 = [f 0 cx 0; 0 f cy 0; 0 0 1 0] + [0 0 0 f T'_x; 0...]: T'_x = -baseline.
  s.baseline_m = -out.p2.at<double>(0, 3) / out.p2.at<double>(0, 0);
  s.disparity_offset_px = s.left.cx_px - s.right.cx_px;
  if (!(s.baseline_m > 0) || s.left.Check() || s.right.Check()) {
    throw std::invalid_argument("cv::stereoRectify returned a degenerate rectification (baseline " +
                                std::to_string(s.baseline_m) + " m)");
  }
  s.Q = DisparityToDepth(s);
  return out;
}

}  // namespace

RectifiedStereo ComputeRectification(const StereoCalibration& calibration, double alpha) {
  return Compute(calibration, alpha).geometry;
}

StereoRectifier::StereoRectifier(const StereoCalibration& calibration, double alpha) {
  Rectification rectification = Compute(calibration, alpha);
  rectified_ = std::move(rectification.geometry);
  identity_ = calibration.rectified;
  size_ = cv::Size(calibration.left.width_px, calibration.left.height_px);
  if (identity_) return;
  try {
    cv::initUndistortRectifyMap(ToCv(calibration.left.K()),
                                DistortionToCv(calibration.left.distortion), rectification.r1,
                                rectification.p1, size_, CV_16SC2, left_map1_, left_map2_);
    cv::initUndistortRectifyMap(ToCv(calibration.right.K()),
                                DistortionToCv(calibration.right.distortion), rectification.r2,
                                rectification.p2, size_, CV_16SC2, right_map1_, right_map2_);
  } catch (const cv::Exception& e) {
    throw std::invalid_argument("cv::initUndistortRectifyMap failed: " + OneLine(e.what()));
  }
}

void StereoRectifier::Rectify(const cv::Mat& left_raw, const cv::Mat& right_raw,
                              cv::Mat* left_rectified, cv::Mat* right_rectified) const {
  if (left_rectified == nullptr || right_rectified == nullptr) {
    throw std::invalid_argument("StereoRectifier::Rectify: null output image");
  }
  auto check = [&](const cv::Mat& image, const char* which) {
    if (image.empty()) {
      throw std::invalid_argument(std::string("StereoRectifier::Rectify: empty ") + which +
                                  " image");
    }
    if (image.size() != size_) {
      throw std::invalid_argument(std::string("StereoRectifier::Rectify: ") + which + " image is " +
                                  std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                                  " px, the calibration " + std::to_string(size_.width) + "x" +
                                  std::to_string(size_.height) + " px");
    }
  };
  check(left_raw, "left");
  check(right_raw, "right");
  if (identity_) {
    // Header copies (the pixels are shared) so that outputs may alias inputs, e.g.
    // Rectify(a, b, &b, &a): assigning *left_rectified first must not change right_raw.
    const cv::Mat left = left_raw;    // NOLINT(performance-unnecessary-copy-initialization)
    const cv::Mat right = right_raw;  // NOLINT(performance-unnecessary-copy-initialization)
    *left_rectified = left;
    *right_rectified = right;
    return;
  }
  cv::Mat left;
  cv::Mat right;
  try {
    cv::remap(left_raw, left, left_map1_, left_map2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
              cv::Scalar::all(0));
    cv::remap(right_raw, right, right_map1_, right_map2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
              cv::Scalar::all(0));
  } catch (const cv::Exception& e) {
    throw std::invalid_argument("StereoRectifier::Rectify: cv::remap failed: " + OneLine(e.what()));
  }
  *left_rectified = left;
  *right_rectified = right;
}

}  // namespace toolframe::camera
