#include "toolframe/camera/stereo.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <vector>

#include "camera/test_cameras.h"

namespace toolframe::camera {
namespace {

using testing::Camera;

StereoCalibration RectifiedPair() {
  StereoCalibration calibration;
  calibration.left = Camera(600, 600, 320, 240, std::vector<double>(5, 0.0));
  calibration.right = Camera(600, 600, 310, 240, std::vector<double>(5, 0.0));  // doffs 10 px
  calibration.right_from_left = Rigid3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.12, 0, 0));
  calibration.rectified = true;
  return calibration;
}

StereoCalibration RawPair() {
  StereoCalibration calibration;
  calibration.left = Camera(600, 602, 322, 238, {-0.2, 0.05, 1e-3, -5e-4, 0});
  calibration.right = Camera(605, 604, 318, 243, {-0.18, 0.04, -8e-4, 6e-4, 0});
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(0.05, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
  calibration.right_from_left = Rigid3(r, -r * Eigen::Vector3d(0.1, 0.002, -0.003));
  return calibration;
}

TEST(StereoCalibration, BaselineIsTheDistanceBetweenCentres) {
  const StereoCalibration calibration = RawPair();
  // Right centre in the left frame: c = -R^T T = (0.1, 0.002, -0.003).
  EXPECT_NEAR(calibration.baseline_m(), Eigen::Vector3d(0.1, 0.002, -0.003).norm(), 1e-15);
  EXPECT_FALSE(calibration.Check());
  EXPECT_FALSE(RectifiedPair().Check());
}

TEST(StereoCalibration, CheckNamesTheBadField) {
  struct Case {
    const char* what;
    std::function<void(StereoCalibration&)> edit;
    StereoField field;
    const char* reason_part;
  };
  const std::vector<Case> raw_cases = {
      {"right fx", [](StereoCalibration& c) { c.right.fx_px = 0; }, StereoField::kRightIntrinsics,
       "fx"},
      {"left D size", [](StereoCalibration& c) { c.left.distortion.resize(3); },
       StereoField::kLeftDistortion, "3 distortion"},
      {"sizes differ", [](StereoCalibration& c) { c.right.width_px = 320; }, StereoField::kWidth,
       "one image size"},
      {"zero baseline", [](StereoCalibration& c) { c.right_from_left.translation.setZero(); },
       StereoField::kTranslation, "zero"},
      {"millimetres", [](StereoCalibration& c) { c.right_from_left.translation *= 1000.0; },
       StereoField::kTranslation, "millimetres"},
      {"swapped", [](StereoCalibration& c) { c.right_from_left.translation.x() *= -1.0; },
       StereoField::kTranslation, "right camera on the right"},
      {"vertical",
       [](StereoCalibration& c) {
         c.right_from_left.translation = {-0.01, 0.1, 0};
       },
       StereoField::kTranslation, "vertical"},
      {"NaN T", [](StereoCalibration& c) { c.right_from_left.translation.y() = std::nan(""); },
       StereoField::kTranslation, "not finite"},
      {"non-unit quaternion",
       [](StereoCalibration& c) { c.right_from_left.rotation.coeffs() *= 1.1; },
       StereoField::kRotation, "orthonormal"},
  };
  for (const Case& c : raw_cases) {
    StereoCalibration calibration = RawPair();
    c.edit(calibration);
    const std::optional<StereoProblem> problem = FindStereoProblem(calibration);
    ASSERT_TRUE(problem) << c.what;
    EXPECT_EQ(problem->field, c.field) << c.what << ": " << problem->reason;
    EXPECT_NE(problem->reason.find(c.reason_part), std::string::npos)
        << c.what << ": " << problem->reason;
    ASSERT_TRUE(calibration.Check());
    EXPECT_NE(calibration.Check()->find(problem->reason), std::string::npos);
  }

  const std::vector<Case> rectified_cases = {
      {"D1 nonzero", [](StereoCalibration& c) { c.left.distortion[0] = 1e-6; },
       StereoField::kLeftDistortion, "rectified"},
      {"D2 nonzero", [](StereoCalibration& c) { c.right.distortion[4] = -1e-3; },
       StereoField::kRightDistortion, "rectified"},
      {"R not identity",
       [](StereoCalibration& c) {
         c.right_from_left.rotation = Eigen::AngleAxisd(1e-6, Eigen::Vector3d::UnitY());
       },
       StereoField::kRotation, "identity"},
      {"T not along x", [](StereoCalibration& c) { c.right_from_left.translation.z() = 1e-6; },
       StereoField::kTranslation, "x axis"},
      {"fy differs", [](StereoCalibration& c) { c.right.fy_px = 601; },
       StereoField::kRightIntrinsics, "fy"},
      {"cy differs", [](StereoCalibration& c) { c.right.cy_px = 241; },
       StereoField::kRightIntrinsics, "cy"},
  };
  for (const Case& c : rectified_cases) {
    StereoCalibration calibration = RectifiedPair();
    c.edit(calibration);
    const std::optional<StereoProblem> problem = FindStereoProblem(calibration);
    ASSERT_TRUE(problem) << c.what;
    EXPECT_EQ(problem->field, c.field) << c.what << ": " << problem->reason;
    EXPECT_NE(problem->reason.find(c.reason_part), std::string::npos)
        << c.what << ": " << problem->reason;
    // The same calibration is fine when it does not claim to be rectified.
    calibration.rectified = false;
    EXPECT_FALSE(calibration.Check()) << c.what << ": " << *calibration.Check();
  }
}

// An already-rectified pair with a disparity offset (cx differs): depth, points and Q agree with
// the pinhole geometry they come from. Exact arithmetic; 1e-12 relative covers rounding.
TEST(RectifiedStereo, DisparityGeometryOfAnAlreadyRectifiedPair) {
  const StereoCalibration calibration = RectifiedPair();
  const RectifiedStereo s = ComputeRectification(calibration);
  EXPECT_DOUBLE_EQ(s.baseline_m, 0.12);
  EXPECT_DOUBLE_EQ(s.focal_px, 600);
  EXPECT_DOUBLE_EQ(s.disparity_offset_px, 10);
  EXPECT_TRUE(s.rectified_left_from_left.isIdentity());
  EXPECT_TRUE(s.left.distortion.empty());

  const Eigen::Vector3d x_in_left(0.3, -0.2, 2.5);
  const Eigen::Vector2d left_px = s.left.Project(x_in_left);
  const Eigen::Vector2d right_px = s.right.Project(calibration.right_from_left * x_in_left);
  EXPECT_NEAR(left_px.y(), right_px.y(), 1e-12);
  const double disparity = left_px.x() - right_px.x();
  EXPECT_NEAR(s.DepthFromDisparity(disparity), 2.5, 1e-12);
  EXPECT_LT((s.PointFromDisparity(left_px.x(), left_px.y(), disparity) - x_in_left).norm(), 1e-12);
  const Eigen::Vector4d h = s.Q * Eigen::Vector4d(left_px.x(), left_px.y(), disparity, 1.0);
  EXPECT_LT((h.head<3>() / h.w() - x_in_left).norm(), 1e-12);

  // At or beyond infinity: no depth.
  EXPECT_TRUE(std::isnan(s.DepthFromDisparity(10.0)));
  EXPECT_TRUE(std::isnan(s.DepthFromDisparity(3.0)));
  EXPECT_FALSE(s.PointFromDisparity(100, 100, 9.0).allFinite());

  // Rectifying a pixel of a rectified camera is the identity.
  const std::optional<Eigen::Vector2d> same = s.RectifyLeftPoint({123.25, 321.5});
  ASSERT_TRUE(same);
  EXPECT_LT((*same - Eigen::Vector2d(123.25, 321.5)).norm(), 1e-12);
}

TEST(RectifiedStereo, QIsExactWhenFxAndFyDiffer) {
  StereoCalibration calibration = RectifiedPair();
  calibration.left.fy_px = 590;
  calibration.right.fy_px = 590;
  const RectifiedStereo s = ComputeRectification(calibration);
  const Eigen::Vector3d x_in_left(-0.4, 0.25, 1.5);
  const Eigen::Vector2d left_px = s.left.Project(x_in_left);
  const Eigen::Vector2d right_px = s.right.Project(calibration.right_from_left * x_in_left);
  const double disparity = left_px.x() - right_px.x();
  const Eigen::Vector4d h = s.Q * Eigen::Vector4d(left_px.x(), left_px.y(), disparity, 1.0);
  EXPECT_LT((h.head<3>() / h.w() - x_in_left).norm(), 1e-12);
  EXPECT_LT((s.PointFromDisparity(left_px.x(), left_px.y(), disparity) - x_in_left).norm(), 1e-12);
}

TEST(RectifiedStereo, ComputeRectificationRejectsBadArguments) {
  StereoCalibration bad = RawPair();
  bad.right_from_left.translation.setZero();
  EXPECT_THROW(ComputeRectification(bad), std::invalid_argument);
  EXPECT_THROW(ComputeRectification(RawPair(), -0.5), std::invalid_argument);
  EXPECT_THROW(ComputeRectification(RawPair(), 1.5), std::invalid_argument);
  EXPECT_THROW(ComputeRectification(RawPair(), std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace toolframe::camera
