// Stereo calibration (the contract of docs/dataset-format.md, "Calibration files") and the
// geometry of its rectified pair. Eigen only: no OpenCV types (docs/camera.md).
//
// Frames:
//   left, right                 the raw cameras of the calibration (K1/D1, K2/D2).
//   rectified_left              the left camera rotated about its centre by R1 =
//   rectified_left_from_left;
//                               same centre as `left`. Rectified images and every 3D point
//                               of RectifiedStereo are in this frame.
//   rectified_right             rectified_left translated by (baseline_m, 0, 0): the same
//   orientation,
//                               centred on the right camera.
// A transform given for the raw left camera (the dataset's `camera_from_hand`, `target_in_camera`)
// maps into the rectified frame with
//   rectified_left_from_hand = RectifiedStereo::RectifiedLeftFromLeft() * camera_from_hand.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "toolframe/camera/pinhole.h"
#include "toolframe/core/rigid3.h"

namespace toolframe::camera {

// Limits of the rig checks. A baseline below 1 um is a zero baseline (no depth); one above 10 m is
// taken for a T written in millimetres (the contract wants metres).
inline constexpr double kMinBaselineM = 1e-6;
inline constexpr double kMaxBaselineM = 10.0;
// Tolerances of the `rectified: 1` checks: |D| entries, |R - I| entries, |T_y|,|T_z| / |T|, and the
// relative difference of fx, fy, cy between the two cameras.
inline constexpr double kRectifiedTolerance = 1e-9;

struct StereoCalibration {
  PinholeCamera left;   // K1, D1 and the image size
  PinholeCamera right;  // K2, D2; same image size as `left`
  // R, T of the file: x_in_right = R * x_in_left + T, T in metres (cv::stereoCalibrate's R, T).
  Rigid3 right_from_left;
  // Images are already rectified: D1 = D2 = 0, R = I, T along -x, equal fx, fy, cy (cx may
  // differ: the disparity offset "doffs" of Middlebury-style data).
  bool rectified = false;

  // Distance between the camera centres, metres (= |T|).
  double baseline_m() const;
  // Why the calibration is unusable, "<field>: <reason>", or nullopt (see FindStereoProblem).
  std::optional<std::string> Check() const;
};

// The part of a StereoCalibration a problem belongs to (the reader maps it to the file key:
// image_width, image_height, K1, D1, K2, D2, R, T).
enum class StereoField {
  kWidth,
  kHeight,
  kLeftIntrinsics,
  kLeftDistortion,
  kRightIntrinsics,
  kRightDistortion,
  kRotation,
  kTranslation,
};

struct StereoProblem {
  StereoField field;
  std::string reason;  // one line
};

// Checks: each camera (FindCameraProblem); both have the same image size; the rotation is a
// rotation (CheckRotation, 1e-6); T finite with kMinBaselineM <= |T| <= kMaxBaselineM; a
// horizontal rig with the right camera on the right: T_x < 0 and |T_x| > |T_y|, |T_x| > |T_z|
// (vertical, swapped or one-behind-the-other rigs are not supported). When `rectified`: the
// constraints listed at StereoCalibration::rectified, with kRectifiedTolerance.
std::optional<StereoProblem> FindStereoProblem(const StereoCalibration& calibration);

// Geometry of the rectified pair. All 3D points are in the rectified_left frame, metres.
struct RectifiedStereo {
  PinholeCamera left;   // rectified left camera: distortion-free, the image size of the calibration
  PinholeCamera right;  // rectified right camera: same fx, fy, cy as `left`
  PinholeCamera left_raw;   // the calibration's left camera (with distortion)
  PinholeCamera right_raw;  // the calibration's right camera
  // R1 of cv::stereoRectify: x_in_rectified_left = rectified_left_from_left * x_in_left.
  Eigen::Matrix3d rectified_left_from_left = Eigen::Matrix3d::Identity();
  // R2: x_in_rectified_right = rectified_right_from_right * x_in_right.
  Eigen::Matrix3d rectified_right_from_right = Eigen::Matrix3d::Identity();
  double baseline_m = 0.0;  // > 0; the rectified right camera is at (baseline_m, 0, 0)
  double focal_px = 0.0;    // fx of both rectified cameras
  // cx_left - cx_right of the rectified cameras, px: 0 when toolframe rectifies; the "doffs" of
  // already-rectified data. Disparity d = u_left - u_right; depth = focal_px * baseline_m / (d -
  // disparity_offset_px).
  double disparity_offset_px = 0.0;
  // Disparity-to-depth matrix: [X Y Z W]^T = Q [u v d 1]^T, point (X, Y, Z) / W in rectified_left,
  // metres. Equals cv::stereoRectify's Q when fx = fy (and is exact also when they differ).
  Eigen::Matrix4d Q = Eigen::Matrix4d::Zero();

  // rectified_left_from_left as a Rigid3 (no translation: the centres coincide).
  Rigid3 RectifiedLeftFromLeft() const;
  // Depth (z in rectified_left, metres) of a rectified left pixel with disparity `disparity_px`
  // = u_left - u_right. NaN when disparity_px - disparity_offset_px <= 0 (at or beyond infinity).
  double DepthFromDisparity(double disparity_px) const;
  // The point seen at rectified left pixel (u_px, v_px) with that disparity, in rectified_left,
  // metres. NaN components when DepthFromDisparity is NaN.
  Eigen::Vector3d PointFromDisparity(double u_px, double v_px, double disparity_px) const;
  // Rectified pixel of a raw (distorted) pixel: cv::undistortPoints(px, K, D, R1, P1) converged
  // to 1e-9 px. nullopt when undistortion fails (PinholeCamera::NormalizedFromPixel) or the ray
  // points behind the rectified camera.
  std::optional<Eigen::Vector2d> RectifyLeftPoint(const Eigen::Vector2d& raw_px) const;
  std::optional<Eigen::Vector2d> RectifyRightPoint(const Eigen::Vector2d& raw_px) const;
  // The inverse: the raw pixel seen at a rectified pixel (what the image remap samples). nullopt
  // when the ray points behind the raw camera.
  std::optional<Eigen::Vector2d> RawLeftPoint(const Eigen::Vector2d& rectified_px) const;
  std::optional<Eigen::Vector2d> RawRightPoint(const Eigen::Vector2d& rectified_px) const;
};

// The rectification of `calibration` (which must pass Check(); std::invalid_argument otherwise).
// Already-rectified calibrations give identity rotations and their own cameras. Otherwise
// cv::stereoRectify with CALIB_ZERO_DISPARITY, output size = input size, and `alpha` in [0, 1]
// (0: only valid pixels are visible, 1: every raw pixel is kept); std::invalid_argument for an
// alpha outside [0, 1]. Implemented in rectify.cpp (OpenCV); StereoRectifier uses the same.
RectifiedStereo ComputeRectification(const StereoCalibration& calibration, double alpha = 0.0);

}  // namespace toolframe::camera
