#include "toolframe/camera/stereo.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace toolframe::camera {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Num(double v) {
  std::ostringstream out;
  out.precision(10);
  out << v;
  return out.str();
}

std::string VectorText(const Eigen::Vector3d& v) {
  return "(" + Num(v.x()) + ", " + Num(v.y()) + ", " + Num(v.z()) + ")";
}

bool RelativelyEqual(double a, double b) {
  return std::abs(a - b) <= kRectifiedTolerance * std::max({1.0, std::abs(a), std::abs(b)});
}

const char* FieldName(StereoField field) {
  switch (field) {
    case StereoField::kWidth:
    case StereoField::kHeight:
      return "image size";
    case StereoField::kLeftIntrinsics:
      return "left";
    case StereoField::kLeftDistortion:
      return "left.distortion";
    case StereoField::kRightIntrinsics:
      return "right";
    case StereoField::kRightDistortion:
      return "right.distortion";
    case StereoField::kRotation:
      return "right_from_left.rotation";
    case StereoField::kTranslation:
      return "right_from_left.translation";
  }
  return "?";
}

std::optional<StereoProblem> FindCameraProblemIn(const PinholeCamera& camera, bool left) {
  const std::optional<CameraProblem> problem = FindCameraProblem(camera);
  if (!problem) return std::nullopt;
  switch (problem->field) {
    case CameraField::kWidth:
      return StereoProblem{StereoField::kWidth, problem->reason};
    case CameraField::kHeight:
      return StereoProblem{StereoField::kHeight, problem->reason};
    case CameraField::kIntrinsics:
      return StereoProblem{left ? StereoField::kLeftIntrinsics : StereoField::kRightIntrinsics,
                           problem->reason};
    case CameraField::kDistortion:
      return StereoProblem{left ? StereoField::kLeftDistortion : StereoField::kRightDistortion,
                           problem->reason};
  }
  return std::nullopt;
}

std::optional<Eigen::Vector2d> RectifyPoint(const PinholeCamera& raw, const Eigen::Matrix3d& r,
                                            const PinholeCamera& rectified,
                                            const Eigen::Vector2d& raw_px) {
  const std::optional<Eigen::Vector2d> n = raw.NormalizedFromPixel(raw_px);
  if (!n) return std::nullopt;
  const Eigen::Vector3d ray = r * Eigen::Vector3d(n->x(), n->y(), 1.0);
  if (!(ray.z() > 0)) return std::nullopt;
  return Eigen::Vector2d(rectified.fx_px * ray.x() / ray.z() + rectified.cx_px,
                         rectified.fy_px * ray.y() / ray.z() + rectified.cy_px);
}

std::optional<Eigen::Vector2d> RawPoint(const PinholeCamera& raw, const Eigen::Matrix3d& r,
                                        const PinholeCamera& rectified,
                                        const Eigen::Vector2d& rectified_px) {
  const Eigen::Vector3d ray_in_rectified((rectified_px.x() - rectified.cx_px) / rectified.fx_px,
                                         (rectified_px.y() - rectified.cy_px) / rectified.fy_px,
                                         1.0);
  const Eigen::Vector3d ray_in_raw = r.transpose() * ray_in_rectified;
  if (!(ray_in_raw.z() > 0)) return std::nullopt;
  return raw.Project(ray_in_raw);
}

}  // namespace

double StereoCalibration::baseline_m() const { return right_from_left.translation.norm(); }

std::optional<std::string> StereoCalibration::Check() const {
  const std::optional<StereoProblem> problem = FindStereoProblem(*this);
  if (!problem) return std::nullopt;
  return std::string(FieldName(problem->field)) + ": " + problem->reason;
}

std::optional<StereoProblem> FindStereoProblem(const StereoCalibration& calibration) {
  if (auto p = FindCameraProblemIn(calibration.left, true)) return p;
  if (auto p = FindCameraProblemIn(calibration.right, false)) return p;
  const PinholeCamera& left = calibration.left;
  const PinholeCamera& right = calibration.right;
  if (left.width_px != right.width_px || left.height_px != right.height_px) {
    return StereoProblem{
        left.width_px != right.width_px ? StereoField::kWidth : StereoField::kHeight,
        "left image is " + std::to_string(left.width_px) + "x" + std::to_string(left.height_px) +
            " px, right " + std::to_string(right.width_px) + "x" + std::to_string(right.height_px) +
            " px; a stereo calibration has one image size"};
  }
  const Eigen::Quaterniond& q = calibration.right_from_left.rotation;
  if (!q.coeffs().allFinite()) {
    return StereoProblem{StereoField::kRotation, "rotation is not finite"};
  }
  if (auto reason = CheckRotation(q.toRotationMatrix())) {
    return StereoProblem{StereoField::kRotation, *reason};
  }
  const Eigen::Vector3d& t = calibration.right_from_left.translation;
  if (!t.allFinite()) {
    return StereoProblem{StereoField::kTranslation, "T " + VectorText(t) + " is not finite"};
  }
  const double baseline = t.norm();
  if (baseline < kMinBaselineM) {
    return StereoProblem{StereoField::kTranslation, "baseline |T| = " + Num(baseline) +
                                                        " m is zero: a stereo rig needs two "
                                                        "separate camera centres"};
  }
  if (baseline > kMaxBaselineM) {
    return StereoProblem{StereoField::kTranslation,
                         "baseline |T| = " + Num(baseline) + " m is more than " +
                             Num(kMaxBaselineM) +
                             " m: T must be in metres (is it in millimetres?)"};
  }
  if (!(t.x() < 0) || !(std::abs(t.x()) > std::abs(t.y())) ||
      !(std::abs(t.x()) > std::abs(t.z()))) {
    return StereoProblem{StereoField::kTranslation,
                         "T " + VectorText(t) +
                             " m is not a horizontal rig with the right camera on the right "
                             "(needs T_x < 0 and |T_x| > |T_y|, |T_z|; swapped or vertical rigs "
                             "are not supported)"};
  }
  if (!calibration.rectified) return std::nullopt;

  // rectified: 1.
  auto zero_distortion = [](const PinholeCamera& camera) {
    return std::all_of(camera.distortion.begin(), camera.distortion.end(),
                       [](double d) { return std::abs(d) <= kRectifiedTolerance; });
  };
  if (!zero_distortion(left)) {
    return StereoProblem{StereoField::kLeftDistortion,
                         "distortion must be zero in a rectified calibration (rectified: 1)"};
  }
  if (!zero_distortion(right)) {
    return StereoProblem{StereoField::kRightDistortion,
                         "distortion must be zero in a rectified calibration (rectified: 1)"};
  }
  const double r_error = (q.toRotationMatrix() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(r_error <= kRectifiedTolerance)) {
    return StereoProblem{StereoField::kRotation,
                         "R must be the identity in a rectified calibration (rectified: 1); max "
                         "|R - I| = " +
                             Num(r_error)};
  }
  if (!(std::abs(t.y()) <= kRectifiedTolerance * baseline) ||
      !(std::abs(t.z()) <= kRectifiedTolerance * baseline)) {
    return StereoProblem{
        StereoField::kTranslation,
        "T " + VectorText(t) +
            " must lie along the x axis in a rectified calibration (rectified: 1)"};
  }
  if (!RelativelyEqual(left.fx_px, right.fx_px) || !RelativelyEqual(left.fy_px, right.fy_px) ||
      !RelativelyEqual(left.cy_px, right.cy_px)) {
    return StereoProblem{StereoField::kRightIntrinsics,
                         "fx, fy and cy must equal the left camera's in a rectified calibration "
                         "(rectified: 1): right fx " +
                             Num(right.fx_px) + " fy " + Num(right.fy_px) + " cy " +
                             Num(right.cy_px) + ", left fx " + Num(left.fx_px) + " fy " +
                             Num(left.fy_px) + " cy " + Num(left.cy_px)};
  }
  return std::nullopt;
}

Rigid3 RectifiedStereo::RectifiedLeftFromLeft() const {
  return Rigid3(Eigen::Matrix3d(rectified_left_from_left), Eigen::Vector3d::Zero());
}

double RectifiedStereo::DepthFromDisparity(double disparity_px) const {
  const double effective = disparity_px - disparity_offset_px;
  if (!(effective > 0)) return kNaN;
  return focal_px * baseline_m / effective;
}

Eigen::Vector3d RectifiedStereo::PointFromDisparity(double u_px, double v_px,
                                                    double disparity_px) const {
  const double z = DepthFromDisparity(disparity_px);
  return {(u_px - left.cx_px) / left.fx_px * z, (v_px - left.cy_px) / left.fy_px * z, z};
}

std::optional<Eigen::Vector2d> RectifiedStereo::RectifyLeftPoint(
    const Eigen::Vector2d& raw_px) const {
  return RectifyPoint(left_raw, rectified_left_from_left, left, raw_px);
}

std::optional<Eigen::Vector2d> RectifiedStereo::RectifyRightPoint(
    const Eigen::Vector2d& raw_px) const {
  return RectifyPoint(right_raw, rectified_right_from_right, right, raw_px);
}

std::optional<Eigen::Vector2d> RectifiedStereo::RawLeftPoint(
    const Eigen::Vector2d& rectified_px) const {
  return RawPoint(left_raw, rectified_left_from_left, left, rectified_px);
}

std::optional<Eigen::Vector2d> RectifiedStereo::RawRightPoint(
    const Eigen::Vector2d& rectified_px) const {
  return RawPoint(right_raw, rectified_right_from_right, right, rectified_px);
}

}  // namespace toolframe::camera
