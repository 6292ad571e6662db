// Pinhole camera with OpenCV's lens distortion model (the model of cv::projectPoints,
// cv::calibrateCamera and cv::stereoCalibrate). Eigen only: no OpenCV types, so any module may
// include it (docs/camera.md).
//
// Pixel coordinates follow OpenCV: (u, v) = (column, row), the centre of the top-left pixel is
// (0, 0). The camera frame is x right, y down, z forward (along the optical axis), metres.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace toolframe::camera {

// Number of distortion coefficients OpenCV's model accepts, in its order:
//   0: none; 4: k1 k2 p1 p2; 5: + k3; 8: + k4 k5 k6 (rational); 12: + s1 s2 s3 s4 (thin prism);
//   14: + tau_x tau_y (tilted sensor, radians).
inline constexpr std::array<std::size_t, 6> kDistortionSizes = {0, 4, 5, 8, 12, 14};

// Largest image side accepted (pixels); larger values are taken for corrupt files.
inline constexpr int kMaxImageSidePx = 65536;

struct PinholeCamera {
  int width_px = 0;   // image columns
  int height_px = 0;  // image rows
  double fx_px = 0.0;
  double fy_px = 0.0;
  double cx_px = 0.0;
  double cy_px = 0.0;
  // No skew: cv::projectPoints ignores K(0,1), so a calibration with skew is rejected when read.
  // OpenCV order k1,k2,p1,p2[,k3[,k4,k5,k6[,s1,s2,s3,s4[,tau_x,tau_y]]]]; a size of
  // kDistortionSizes. Empty (or all zero) means distortion-free.
  std::vector<double> distortion;

  // [fx 0 cx; 0 fy cy; 0 0 1].
  Eigen::Matrix3d K() const;
  // True when `distortion` is empty or all zero.
  bool IsDistortionFree() const;

  // Pixel of a point in the camera frame, with distortion: the same arithmetic as
  // cv::projectPoints (rvec = tvec = 0). Precondition x_in_camera.z() > 0; otherwise returns
  // (NaN, NaN). Points far outside the field of view may land on a fold of the distortion
  // polynomial, exactly as in OpenCV.
  Eigen::Vector2d Project(const Eigen::Vector3d& x_in_camera) const;

  // Normalised coordinates (x/z, y/z) of the ray through pixel `px`: the inverse of Project up to
  // depth, what cv::undistortPoints returns without R and P. Iterative (damped Newton on the
  // analytic Jacobian, started at the distorted point like OpenCV) run to the rounding floor and
  // accepted only when the residual is below 1e-12 in normalised units (about 1e-9 px). nullopt
  // when it does not converge, or converges off the unfolded branch of the distortion map
  // (radial factor <= 0 or Jacobian determinant <= 0: `px` lies beyond the fold of the
  // distortion polynomial, where no ray of the lens's field of view lands).
  std::optional<Eigen::Vector2d> NormalizedFromPixel(const Eigen::Vector2d& px) const;

  // The pixel of the same ray in the distortion-free camera with the same K (cv::undistortPoints
  // with P = K). nullopt as NormalizedFromPixel.
  std::optional<Eigen::Vector2d> UndistortPixel(const Eigen::Vector2d& px) const;

  // The point at depth `depth_m` (its z coordinate, not the range) on the ray through `px`, in
  // the camera frame. Closed form, for a distortion-free camera only (a rectified camera, or a
  // pixel from UndistortPixel); throws std::logic_error when IsDistortionFree() is false.
  Eigen::Vector3d Unproject(const Eigen::Vector2d& px, double depth_m) const;

  // Why the camera is unusable, or nullopt (see FindCameraProblem).
  std::optional<std::string> Check() const;
};

// OpenCV's computeTiltProjectionMatrix (calib3d/distortion_model.hpp): the homography from the
// distorted normalised plane to the tilted sensor plane (coefficients tau_x, tau_y, radians).
Eigen::Matrix3d TiltMatrix(double tau_x, double tau_y);

// The part of a PinholeCamera a problem belongs to (the calibration reader maps it to a file key:
// image_width, image_height, K, D).
enum class CameraField { kWidth, kHeight, kIntrinsics, kDistortion };

struct CameraProblem {
  CameraField field;
  std::string reason;  // one line, names the value
};

// Checks, in this order: width_px and height_px in [1, kMaxImageSidePx]; fx_px, fy_px finite and
// > 0; cx_px, cy_px finite and inside the image extended by one image size on every side
// (cx in [-width, 2 width], cy in [-height, 2 height]: generous, rectified cameras may have their
// principal point outside the image); distortion size in kDistortionSizes and every coefficient
// finite.
std::optional<CameraProblem> FindCameraProblem(const PinholeCamera& camera);

}  // namespace toolframe::camera
