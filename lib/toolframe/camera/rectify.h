// Stereo image rectification with OpenCV (the only camera header that includes OpenCV).
// Frames and the point-level geometry are in stereo.h (RectifiedStereo); docs/camera.md.
#pragma once

#include <opencv2/core.hpp>

#include "toolframe/camera/stereo.h"

namespace toolframe::camera {

// Rectifies image pairs of one calibration. The maps are computed once, in the constructor
// (cv::stereoRectify with CALIB_ZERO_DISPARITY, then cv::initUndistortRectifyMap with CV_16SC2
// fixed-point maps: 1/32 px interpolation steps); Rectify() is const and thread-safe.
// For an already-rectified calibration (calibration.rectified) it is the identity: Rectify()
// returns the input images themselves (shared data, no copy).
class StereoRectifier {
 public:
  // `calibration` must pass Check() and `alpha` be in [0, 1] (see ComputeRectification);
  // std::invalid_argument otherwise. The output images have the calibration's image size.
  explicit StereoRectifier(const StereoCalibration& calibration, double alpha = 0.0);

  // Rectified images of one raw pair: cv::remap with bilinear interpolation, pixels that see
  // outside the raw image set to 0. Any image type cv::remap accepts (8/16-bit, float; 1 to 4
  // channels); bilinear interpolation suits intensity images, not label or depth images.
  // Outputs may alias the inputs. std::invalid_argument (programmer errors) for a null output,
  // an empty image or one whose size differs from the calibration's (callers check the size
  // of images they load against the calibration and report an InputError with the file).
  void Rectify(const cv::Mat& left_raw, const cv::Mat& right_raw, cv::Mat* left_rectified,
               cv::Mat* right_rectified) const;

  // The geometry of the rectified images (identical to ComputeRectification(calibration, alpha)).
  const RectifiedStereo& rectified() const { return rectified_; }
  bool is_identity() const { return identity_; }
  cv::Size image_size() const { return size_; }

 private:
  RectifiedStereo rectified_;
  bool identity_ = false;
  cv::Size size_;
  cv::Mat left_map1_, left_map2_, right_map1_, right_map2_;
};

}  // namespace toolframe::camera
