#include "toolframe/camera/pinhole.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <random>
#include <stdexcept>
#include <vector>

namespace toolframe::camera {
namespace {

PinholeCamera MakeCamera(std::vector<double> distortion) {
  PinholeCamera camera;
  camera.width_px = 640;
  camera.height_px = 480;
  camera.fx_px = 610.5;
  camera.fy_px = 604.25;
  camera.cx_px = 321.3;
  camera.cy_px = 238.7;
  camera.distortion = std::move(distortion);
  return camera;
}

// Random coefficients of the first `size` entries of OpenCV's order, of magnitudes seen in real
// lenses (strong enough to matter, mild enough that the image stays inside the unfolded region).
std::vector<double> RandomDistortion(std::size_t size, std::mt19937* rng) {
  auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<>(lo, hi)(*rng);
  };
  const std::vector<double> all = {
      uniform(-0.3, 0.1),   uniform(-0.05, 0.1),  uniform(-2e-3, 2e-3),  // k1 k2 p1
      uniform(-2e-3, 2e-3), uniform(-0.02, 0.02), uniform(-0.05, 0.05),  // p2 k3 k4
      uniform(-0.02, 0.02), uniform(-0.01, 0.01), uniform(-2e-3, 2e-3),  // k5 k6 s1
      uniform(-1e-3, 1e-3), uniform(-2e-3, 2e-3), uniform(-1e-3, 1e-3),  // s2 s3 s4
      uniform(-0.03, 0.03), uniform(-0.03, 0.03)};                       // tau_x tau_y
  return std::vector<double>(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(size));
}

cv::Mat CvK(const PinholeCamera& camera) {
  return (cv::Mat_<double>(3, 3) << camera.fx_px, 0, camera.cx_px, 0, camera.fy_px, camera.cy_px, 0,
          0, 1);
}

cv::Mat CvD(const PinholeCamera& camera) {
  if (camera.distortion.empty()) return cv::Mat();
  return cv::Mat(camera.distortion, true).reshape(1, 1);
}

TEST(PinholeCamera, KMatrixLayout) {
  const PinholeCamera camera = MakeCamera({});
  Eigen::Matrix3d expected;
  expected << 610.5, 0, 321.3, 0, 604.25, 238.7, 0, 0, 1;
  EXPECT_EQ(camera.K(), expected);
}

// Project must be cv::projectPoints. Tolerance 1e-9 px: both evaluate the same double-precision
// expression in the same order; measured differences are a few 1e-13 px.
TEST(PinholeCamera, ProjectMatchesCvProjectPointsForEveryDistortionSize) {
  std::mt19937 rng(20240611);
  double worst_px = 0;
  for (std::size_t size : kDistortionSizes) {
    for (int trial = 0; trial < 20; ++trial) {
      const PinholeCamera camera = MakeCamera(RandomDistortion(size, &rng));
      std::vector<cv::Point3d> points;
      std::uniform_real_distribution<> slope(-0.7, 0.7), depth(0.2, 5.0);
      for (int i = 0; i < 200; ++i) {
        const double z = depth(rng);
        points.emplace_back(slope(rng) * z, slope(rng) * z, z);
      }
      std::vector<cv::Point2d> expected;
      cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), CvK(camera), CvD(camera),
                        expected);
      for (std::size_t i = 0; i < points.size(); ++i) {
        const Eigen::Vector2d px = camera.Project({points[i].x, points[i].y, points[i].z});
        const double error = (px - Eigen::Vector2d(expected[i].x, expected[i].y)).norm();
        worst_px = std::max(worst_px, error);
        ASSERT_LT(error, 1e-9) << "size " << size << " point " << i;
      }
    }
  }
  std::cout << "[ measured ] Project vs cv::projectPoints: worst " << worst_px << " px\n";
}

TEST(PinholeCamera, ProjectBehindTheCameraIsNaN) {
  const PinholeCamera camera = MakeCamera({-0.2, 0.05, 0, 0, 0});
  EXPECT_FALSE(camera.Project({0.1, 0.2, 0.0}).allFinite());
  EXPECT_FALSE(camera.Project({0.1, 0.2, -1.0}).allFinite());
}

// Undistortion against cv::undistortPoints run to convergence (its default is 5 fixed-point
// iterations, far from converged for k1 = -0.3 at the image corners). Tolerance 1e-9 px: both
// solve the same equation to a reprojection error of ~1e-12 px (OpenCV: criteria EPS 1e-12 px;
// ours: 1e-12 normalised, and Newton lands at the rounding floor); measured worst ~2e-12 px. The
// round trip Project(NormalizedFromPixel(px)) is checked at the same 1e-9 px.
TEST(PinholeCamera, UndistortMatchesCvUndistortPointsAndRoundTrips) {
  std::mt19937 rng(777);
  double worst_cv_px = 0;
  double worst_round_trip_px = 0;
  for (std::size_t size : kDistortionSizes) {
    for (int trial = 0; trial < 20; ++trial) {
      const PinholeCamera camera = MakeCamera(RandomDistortion(size, &rng));
      std::vector<cv::Point2d> pixels;
      std::uniform_real_distribution<> u(0, 639), v(0, 479);
      for (int i = 0; i < 200; ++i) pixels.emplace_back(u(rng), v(rng));
      std::vector<cv::Point2d> expected;
      cv::undistortPoints(
          pixels, expected, CvK(camera), CvD(camera), cv::noArray(), CvK(camera),
          cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100000, 1e-12));
      for (std::size_t i = 0; i < pixels.size(); ++i) {
        const Eigen::Vector2d px(pixels[i].x, pixels[i].y);
        const std::optional<Eigen::Vector2d> undistorted = camera.UndistortPixel(px);
        ASSERT_TRUE(undistorted) << "size " << size << " pixel " << px.transpose();
        const double cv_error =
            (*undistorted - Eigen::Vector2d(expected[i].x, expected[i].y)).norm();
        worst_cv_px = std::max(worst_cv_px, cv_error);
        ASSERT_LT(cv_error, 1e-9) << "size " << size << " pixel " << px.transpose();

        const std::optional<Eigen::Vector2d> n = camera.NormalizedFromPixel(px);
        ASSERT_TRUE(n);
        const double round_trip = (camera.Project({n->x(), n->y(), 1.0}) - px).norm();
        worst_round_trip_px = std::max(worst_round_trip_px, round_trip);
        ASSERT_LT(round_trip, 1e-9);
      }
    }
  }
  std::cout << "[ measured ] UndistortPixel vs cv::undistortPoints: worst " << worst_cv_px
            << " px; Project(NormalizedFromPixel(px)) - px: worst " << worst_round_trip_px
            << " px\n";
}

TEST(PinholeCamera, NormalizedFromPixelRecoversTheRayOfProject) {
  std::mt19937 rng(4242);
  const PinholeCamera camera = MakeCamera(RandomDistortion(14, &rng));
  std::uniform_real_distribution<> slope(-0.6, 0.6);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector2d ray(slope(rng), slope(rng));
    const std::optional<Eigen::Vector2d> n =
        camera.NormalizedFromPixel(camera.Project({ray.x(), ray.y(), 1.0}));
    ASSERT_TRUE(n);
    // Normalised units; 1e-11 is about 1e-8 px at f = 600 px.
    EXPECT_LT((*n - ray).norm(), 1e-11);
  }
}

TEST(PinholeCamera, NormalizedFromPixelRefusesPixelsBeyondTheFold) {
  // k1 = -0.5: the radial map r (1 - 0.5 r^2) peaks at r = 0.816 (r_d = 0.544) and folds back;
  // a pixel at r_d = 0.8 has no preimage on the unfolded branch.
  const PinholeCamera camera = MakeCamera({-0.5, 0, 0, 0});
  const Eigen::Vector2d far(camera.cx_px + 0.8 * camera.fx_px, camera.cy_px);
  EXPECT_FALSE(camera.NormalizedFromPixel(far));
  const Eigen::Vector2d near(camera.cx_px + 0.3 * camera.fx_px, camera.cy_px);
  EXPECT_TRUE(camera.NormalizedFromPixel(near));
}

TEST(PinholeCamera, UnprojectIsTheInverseOfProjectForADistortionFreeCamera) {
  for (const std::vector<double>& zero : {std::vector<double>{}, std::vector<double>(5, 0.0)}) {
    const PinholeCamera camera = MakeCamera(zero);
    const Eigen::Vector3d x_in_camera(0.12, -0.34, 1.7);
    const Eigen::Vector3d back = camera.Unproject(camera.Project(x_in_camera), x_in_camera.z());
    EXPECT_LT((back - x_in_camera).norm(), 1e-14);
  }
  EXPECT_THROW(MakeCamera({-0.1, 0, 0, 0}).Unproject({1, 2}, 1.0), std::logic_error);
}

TEST(PinholeCamera, CheckNamesTheBadField) {
  EXPECT_FALSE(MakeCamera({}).Check());
  EXPECT_FALSE(MakeCamera(std::vector<double>(14, 0.0)).Check());

  struct Case {
    const char* what;
    PinholeCamera camera;
    CameraField field;
    const char* reason_part;
  };
  std::vector<Case> cases;
  auto add = [&](const char* what, auto edit, CameraField field, const char* part) {
    PinholeCamera camera = MakeCamera({0.1, 0.01, 0, 0, 0});
    edit(camera);
    cases.push_back({what, camera, field, part});
  };
  add(
      "zero width", [](PinholeCamera& c) { c.width_px = 0; }, CameraField::kWidth, "width 0");
  add(
      "huge height", [](PinholeCamera& c) { c.height_px = 70000; }, CameraField::kHeight,
      "height 70000");
  add(
      "negative fx", [](PinholeCamera& c) { c.fx_px = -600; }, CameraField::kIntrinsics, "fx");
  add(
      "NaN fy", [](PinholeCamera& c) { c.fy_px = std::nan(""); }, CameraField::kIntrinsics, "fy");
  add(
      "cx far out", [](PinholeCamera& c) { c.cx_px = 1500; }, CameraField::kIntrinsics, "cx");
  add(
      "cy far out", [](PinholeCamera& c) { c.cy_px = -500; }, CameraField::kIntrinsics, "cy");
  add(
      "7 coefficients", [](PinholeCamera& c) { c.distortion.resize(7, 0.0); },
      CameraField::kDistortion, "7 distortion coefficients");
  add(
      "infinite p2",
      [](PinholeCamera& c) { c.distortion[3] = std::numeric_limits<double>::infinity(); },
      CameraField::kDistortion, "p2");
  for (const Case& c : cases) {
    const std::optional<CameraProblem> problem = FindCameraProblem(c.camera);
    ASSERT_TRUE(problem) << c.what;
    EXPECT_EQ(problem->field, c.field) << c.what;
    EXPECT_NE(problem->reason.find(c.reason_part), std::string::npos)
        << c.what << ": " << problem->reason;
    EXPECT_EQ(c.camera.Check(), problem->reason);
  }
  // Generous margin: a principal point just outside the image is accepted.
  PinholeCamera outside = MakeCamera({});
  outside.cx_px = -100;
  outside.cy_px = 900;
  EXPECT_FALSE(outside.Check());
}

}  // namespace
}  // namespace toolframe::camera
