#include "toolframe/camera/rectify.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <random>
#include <stdexcept>
#include <vector>

#include "camera/test_cameras.h"
#include "toolframe/camera/calibration_io.h"

namespace toolframe::camera {
namespace {

constexpr int kWidth = 640;
constexpr int kHeight = 480;

using testing::Camera;

// A raw rig: 640x480, barrel distortion (k1 = -0.2), the right camera rotated by 3 degrees about
// a tilted axis, centres 0.1 m apart (mostly along x).
StereoCalibration RawRig() {
  StereoCalibration calibration;
  calibration.left = Camera(600, 602, 322, 238, {-0.2, 0.05, 1e-3, -5e-4, 0.01});
  calibration.right = Camera(605, 604, 318, 243, {-0.18, 0.04, -8e-4, 6e-4, 0});
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(3.0 * M_PI / 180.0, Eigen::Vector3d(0.3, 1.0, 0.2).normalized())
          .toRotationMatrix();
  const Eigen::Vector3d right_centre_in_left(0.1, 0.002, -0.003);
  calibration.right_from_left = Rigid3(r, -r * right_centre_in_left);
  return calibration;
}

cv::Mat CvMatrix(const Eigen::MatrixXd& m) {
  cv::Mat out(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_64F);
  for (int r = 0; r < out.rows; ++r) {
    for (int c = 0; c < out.cols; ++c) out.at<double>(r, c) = m(r, c);
  }
  return out;
}

Eigen::MatrixXd EigenMatrix(const cv::Mat& m) {
  Eigen::MatrixXd out(m.rows, m.cols);
  for (int r = 0; r < m.rows; ++r) {
    for (int c = 0; c < m.cols; ++c) out(r, c) = m.at<double>(r, c);
  }
  return out;
}

bool Inside(const Eigen::Vector2d& px, double margin) {
  return px.x() >= margin && px.y() >= margin && px.x() <= kWidth - 1 - margin &&
         px.y() <= kHeight - 1 - margin;
}

// Random scene points seen by both raw cameras (left pixel uniform, depth 0.5-3 m).
struct Observation {
  Eigen::Vector3d x_in_left;
  Eigen::Vector2d left_px, right_px;
};

std::vector<Observation> Observe(const StereoCalibration& rig, int count, std::mt19937* rng) {
  std::uniform_real_distribution<> u(5, kWidth - 6), v(5, kHeight - 6), depth(0.5, 3.0);
  std::vector<Observation> out;
  while (static_cast<int>(out.size()) < count) {
    const Eigen::Vector2d left_px(u(*rng), v(*rng));
    const std::optional<Eigen::Vector2d> n = rig.left.NormalizedFromPixel(left_px);
    if (!n) continue;
    const Eigen::Vector3d x_in_left = depth(*rng) * Eigen::Vector3d(n->x(), n->y(), 1.0);
    const Eigen::Vector2d right_px = rig.right.Project(rig.right_from_left * x_in_left);
    if (!Inside(right_px, 5)) continue;
    out.push_back({x_in_left, rig.left.Project(x_in_left), right_px});
  }
  return out;
}

// Rectified pixels of raw pixels: rows agree and disparity triangulates the scene point in the
// rectified left frame. Point geometry is closed-form double precision plus a Newton
// undistortion at the rounding floor, so rows agree to ~1e-12 px (measured); the bound 1e-9 px
// leaves margin for other compilers and libm. (The 0.05 px budget belongs to image remapping,
// whose maps are quantised to 1/32 px; tested below.) Points: a 1e-9 px disparity error at the
// smallest disparity here (~20 px at 3 m) is 1.5e-10 m in depth; bound 1e-9 m.
TEST(StereoRectification, RectifiedPointsShareRowsAndTriangulate) {
  const StereoCalibration rig = RawRig();
  const RectifiedStereo s = ComputeRectification(rig);
  std::mt19937 rng(1234);
  double worst_row_px = 0;
  double worst_point_m = 0;
  double worst_cv_px = 0;
  double worst_inverse_px = 0;
  const cv::Mat k1 = CvMatrix(rig.left.K());
  const cv::Mat d1 = cv::Mat(rig.left.distortion, true).reshape(1, 1);
  const cv::Mat r1 = CvMatrix(s.rectified_left_from_left);
  const cv::Mat p1 = CvMatrix(s.left.K());
  for (const Observation& o : Observe(rig, 2000, &rng)) {
    const std::optional<Eigen::Vector2d> left = s.RectifyLeftPoint(o.left_px);
    const std::optional<Eigen::Vector2d> right = s.RectifyRightPoint(o.right_px);
    ASSERT_TRUE(left && right);
    const double row = std::abs(left->y() - right->y());
    worst_row_px = std::max(worst_row_px, row);
    ASSERT_LT(row, 1e-9) << o.left_px.transpose();

    const Eigen::Vector3d x_in_rectified_left = s.RectifiedLeftFromLeft() * o.x_in_left;
    EXPECT_LT((x_in_rectified_left - s.rectified_left_from_left * o.x_in_left).norm(), 1e-15);
    const Eigen::Vector3d p = s.PointFromDisparity(left->x(), left->y(), left->x() - right->x());
    const double point_error = (p - x_in_rectified_left).norm();
    worst_point_m = std::max(worst_point_m, point_error);
    ASSERT_LT(point_error, 1e-9);
    const Eigen::Vector4d h =
        s.Q * Eigen::Vector4d(left->x(), left->y(), left->x() - right->x(), 1);
    ASSERT_LT((h.head<3>() / h.w() - x_in_rectified_left).norm(), 1e-9);

    // The same mapping as cv::undistortPoints with R1, P1, iterated to convergence (tolerance as
    // in pinhole_test).
    std::vector<cv::Point2d> cv_out;
    cv::undistortPoints(
        std::vector<cv::Point2d>{{o.left_px.x(), o.left_px.y()}}, cv_out, k1, d1, r1, p1,
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100000, 1e-12));
    const double cv_error = (*left - Eigen::Vector2d(cv_out[0].x, cv_out[0].y)).norm();
    worst_cv_px = std::max(worst_cv_px, cv_error);
    ASSERT_LT(cv_error, 1e-9);

    const std::optional<Eigen::Vector2d> raw = s.RawLeftPoint(*left);
    ASSERT_TRUE(raw);
    worst_inverse_px = std::max(worst_inverse_px, (*raw - o.left_px).norm());
    ASSERT_LT((*raw - o.left_px).norm(), 1e-9);
  }
  std::cout << "[ measured ] rectified rows: worst " << worst_row_px
            << " px; triangulated points: worst " << worst_point_m
            << " m; vs cv::undistortPoints(R1, P1): worst " << worst_cv_px
            << " px; RawLeftPoint(RectifyLeftPoint(px)) - px: worst " << worst_inverse_px
            << " px\n";
}

// ComputeRectification is cv::stereoRectify(CALIB_ZERO_DISPARITY) re-expressed, and the two
// rectified cameras share one orientation (R2 R R1^T = I).
TEST(StereoRectification, GeometryMatchesCvStereoRectify) {
  const StereoCalibration rig = RawRig();
  const RectifiedStereo s = ComputeRectification(rig);
  cv::Mat r1, r2, p1, p2, q;
  cv::stereoRectify(CvMatrix(rig.left.K()), cv::Mat(rig.left.distortion, true).reshape(1, 1),
                    CvMatrix(rig.right.K()), cv::Mat(rig.right.distortion, true).reshape(1, 1),
                    cv::Size(kWidth, kHeight), CvMatrix(rig.right_from_left.RotationMatrix()),
                    CvMatrix(rig.right_from_left.translation), r1, r2, p1, p2, q,
                    cv::CALIB_ZERO_DISPARITY, 0.0, cv::Size(kWidth, kHeight));
  EXPECT_LT((EigenMatrix(r1) - s.rectified_left_from_left).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((EigenMatrix(r2) - s.rectified_right_from_right).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((EigenMatrix(p1).leftCols(3) - s.left.K()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((EigenMatrix(p2).leftCols(3) - s.right.K()).cwiseAbs().maxCoeff(), 1e-12);
  // Q: relative, entries range from 1e-3 to 1e3.
  const Eigen::MatrixXd cv_q = EigenMatrix(q);
  EXPECT_LT((cv_q - s.Q).cwiseAbs().maxCoeff(), 1e-12 * cv_q.cwiseAbs().maxCoeff()) << cv_q;
  EXPECT_DOUBLE_EQ(s.disparity_offset_px, 0.0);
  EXPECT_NEAR(s.baseline_m, rig.baseline_m(), 1e-15);
  EXPECT_TRUE(s.left.IsDistortionFree());
  const Eigen::Matrix3d shared = s.rectified_right_from_right *
                                 rig.right_from_left.RotationMatrix() *
                                 s.rectified_left_from_left.transpose();
  EXPECT_LT((shared - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-14);
  // The rectified right camera sits at (baseline, 0, 0) in rectified_left.
  const Eigen::Vector3d right_centre_in_left =
      -(rig.right_from_left.RotationMatrix().transpose() * rig.right_from_left.translation);
  EXPECT_LT(
      (s.rectified_left_from_left * right_centre_in_left - Eigen::Vector3d(s.baseline_m, 0, 0))
          .norm(),
      1e-15);
}

// Rectify() on coordinate images: a raw image whose pixels hold their own column (row) + 1
// rectifies to an image holding, at each rectified pixel, the raw position the map samples
// (bilinear interpolation of a linear function is exact). That raw position must rectify back to
// the pixel. Tolerance 0.05 px: CV_16SC2 maps round raw positions to 1/32 px (at most
// sqrt(2)/64 = 0.022 px), stretched by at most ~1.3 by the rectification, plus float32 storage.
TEST(StereoRectification, ImageRemapAgreesWithRectifyPointEverywhere) {
  const StereoCalibration rig = RawRig();
  const StereoRectifier rectifier(rig);
  ASSERT_FALSE(rectifier.is_identity());
  const RectifiedStereo& s = rectifier.rectified();
  cv::Mat column(kHeight, kWidth, CV_32FC1), row(kHeight, kWidth, CV_32FC1);
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      column.at<float>(v, u) = static_cast<float>(u + 1);
      row.at<float>(v, u) = static_cast<float>(v + 1);
    }
  }
  cv::Mat left_column, right_column, left_row, right_row;
  rectifier.Rectify(column, column, &left_column, &right_column);
  rectifier.Rectify(row, row, &left_row, &right_row);
  ASSERT_EQ(left_column.size(), cv::Size(kWidth, kHeight));
  ASSERT_EQ(left_column.type(), CV_32FC1);
  double worst_px = 0;
  int checked = 0;
  for (int side = 0; side < 2; ++side) {
    const cv::Mat& cols = side == 0 ? left_column : right_column;
    const cv::Mat& rows = side == 0 ? left_row : right_row;
    for (int v = 0; v < kHeight; v += 3) {
      for (int u = 0; u < kWidth; u += 3) {
        const Eigen::Vector2d q(u, v);
        const std::optional<Eigen::Vector2d> expected_raw =
            side == 0 ? s.RawLeftPoint(q) : s.RawRightPoint(q);
        if (!expected_raw || !Inside(*expected_raw, 1.0)) continue;  // border pixels mix in 0
        const Eigen::Vector2d raw(cols.at<float>(v, u) - 1.0, rows.at<float>(v, u) - 1.0);
        const std::optional<Eigen::Vector2d> back =
            side == 0 ? s.RectifyLeftPoint(raw) : s.RectifyRightPoint(raw);
        ASSERT_TRUE(back);
        const double error = (*back - q).norm();
        worst_px = std::max(worst_px, error);
        ++checked;
        ASSERT_LT(error, 0.05) << "side " << side << " pixel " << q.transpose();
      }
    }
  }
  EXPECT_GT(checked, 40000);
  std::cout << "[ measured ] Rectify() vs RectifyLeft/RightPoint over " << checked
            << " pixels: worst " << worst_px << " px\n";
}

// A rendered dot moves where RectifyLeftPoint / RectifyRightPoint say. Gaussian dots (sigma 1.5
// px) are drawn in the raw images at known sub-pixel positions; the intensity centroid of each
// rectified dot must be within 0.25 px of the predicted position (the brief allows 1 px). The
// centroid of a blob moves under a non-linear map only to second order (sigma^2 x curvature,
// < 0.01 px here); 8-bit quantisation, bilinear resampling and the 1/32 px maps add a few
// hundredths.
TEST(StereoRectification, RenderedDotsLandWhereRectifyPointSays) {
  const StereoCalibration rig = RawRig();
  const StereoRectifier rectifier(rig);
  const RectifiedStereo& s = rectifier.rectified();
  constexpr double kSigma = 1.5;
  std::vector<Eigen::Vector2d> dots;
  for (int i = 0; i < 7; ++i) {
    for (int j = 0; j < 5; ++j) {
      dots.emplace_back(60.3 + 86.7 * i, 50.6 + 93.1 * j);
    }
  }
  auto render = [&](int type) {
    cv::Mat image = cv::Mat::zeros(kHeight, kWidth, type);
    for (const Eigen::Vector2d& dot : dots) {
      for (int v = static_cast<int>(dot.y()) - 6; v <= static_cast<int>(dot.y()) + 7; ++v) {
        for (int u = static_cast<int>(dot.x()) - 6; u <= static_cast<int>(dot.x()) + 7; ++u) {
          const double d2 = (Eigen::Vector2d(u, v) - dot).squaredNorm();
          const double value = 250.0 * std::exp(-d2 / (2 * kSigma * kSigma));
          if (type == CV_32FC1) {
            image.at<float>(v, u) = static_cast<float>(value);
          } else {
            const auto level = static_cast<unsigned char>(std::lround(value));
            image.at<cv::Vec3b>(v, u) = cv::Vec3b(level, level, level);
          }
        }
      }
    }
    return image;
  };
  const cv::Mat left_raw = render(CV_32FC1);
  const cv::Mat right_raw = render(CV_8UC3);
  cv::Mat left, right;
  rectifier.Rectify(left_raw, right_raw, &left, &right);
  ASSERT_EQ(right.type(), CV_8UC3);
  auto centroid = [](const cv::Mat& image, const Eigen::Vector2d& around) {
    double sum = 0;
    Eigen::Vector2d weighted = Eigen::Vector2d::Zero();
    const int u0 = static_cast<int>(std::lround(around.x()));
    const int v0 = static_cast<int>(std::lround(around.y()));
    for (int v = v0 - 8; v <= v0 + 8; ++v) {
      for (int u = u0 - 8; u <= u0 + 8; ++u) {
        if (u < 0 || v < 0 || u >= image.cols || v >= image.rows) continue;
        const double w =
            image.type() == CV_32FC1 ? image.at<float>(v, u) : image.at<cv::Vec3b>(v, u)[0];
        sum += w;
        weighted += w * Eigen::Vector2d(u, v);
      }
    }
    return Eigen::Vector2d(weighted / sum);
  };
  double worst_px = 0;
  int checked = 0;
  for (const Eigen::Vector2d& dot : dots) {
    for (int side = 0; side < 2; ++side) {
      const std::optional<Eigen::Vector2d> expected =
          side == 0 ? s.RectifyLeftPoint(dot) : s.RectifyRightPoint(dot);
      ASSERT_TRUE(expected);
      if (!Inside(*expected, 10)) continue;  // cropped by alpha = 0
      const double error = (centroid(side == 0 ? left : right, *expected) - *expected).norm();
      worst_px = std::max(worst_px, error);
      ++checked;
      EXPECT_LT(error, 0.25) << "side " << side << " dot " << dot.transpose();
    }
  }
  EXPECT_GT(checked, 50);
  std::cout << "[ measured ] rendered dots: worst centroid offset " << worst_px << " px over "
            << checked << " dots\n";
}

TEST(StereoRectification, AlreadyRectifiedCalibrationIsTheIdentity) {
  const StereoCalibration rectified =
      ReadStereoCalibration(std::filesystem::path(TOOLFRAME_SOURCE_DIR) / "tests" / "camera" /
                            "data" / "stereo-tsukuba.yaml");
  const StereoRectifier rectifier(rectified, 0.5);  // alpha has no effect here
  EXPECT_TRUE(rectifier.is_identity());
  const cv::Mat left(288, 384, CV_8UC1, cv::Scalar(7));
  const cv::Mat right(288, 384, CV_8UC3, cv::Scalar(1, 2, 3));
  cv::Mat left_out, right_out;
  rectifier.Rectify(left, right, &left_out, &right_out);
  EXPECT_EQ(left_out.data, left.data);  // shared, not copied
  EXPECT_EQ(right_out.data, right.data);
  const RectifiedStereo& s = rectifier.rectified();
  EXPECT_EQ(s.left.K(), rectified.left.K());
  EXPECT_TRUE(s.rectified_left_from_left.isIdentity());
  EXPECT_DOUBLE_EQ(s.baseline_m, 0.1);
  EXPECT_DOUBLE_EQ(s.focal_px, 615.0);
  // 615 px * 0.1 m / 30.75 px = 2 m.
  EXPECT_DOUBLE_EQ(s.DepthFromDisparity(30.75), 2.0);
}

TEST(StereoRectification, RectifyRejectsProgrammerErrorsAndAllowsAliasing) {
  const StereoRectifier rectifier(RawRig());
  const cv::Mat good(kHeight, kWidth, CV_8UC1, cv::Scalar(100));
  const cv::Mat small(kHeight / 2, kWidth / 2, CV_8UC1, cv::Scalar(100));
  cv::Mat left, right;
  EXPECT_THROW(rectifier.Rectify(small, good, &left, &right), std::invalid_argument);
  EXPECT_THROW(rectifier.Rectify(good, small, &left, &right), std::invalid_argument);
  EXPECT_THROW(rectifier.Rectify(cv::Mat(), good, &left, &right), std::invalid_argument);
  EXPECT_THROW(rectifier.Rectify(good, good, nullptr, &right), std::invalid_argument);

  cv::Mat in_left(kHeight, kWidth, CV_8UC1), in_right(kHeight, kWidth, CV_8UC1);
  cv::randu(in_left, 0, 255);
  cv::randu(in_right, 0, 255);
  rectifier.Rectify(in_left, in_right, &left, &right);
  cv::Mat alias_left = in_left.clone(), alias_right = in_right.clone();
  rectifier.Rectify(alias_left, alias_right, &alias_left, &alias_right);
  EXPECT_EQ(cv::norm(alias_left, left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(alias_right, right, cv::NORM_INF), 0.0);
  cv::Mat swapped_left = in_left.clone(), swapped_right = in_right.clone();
  rectifier.Rectify(swapped_left, swapped_right, &swapped_right, &swapped_left);
  EXPECT_EQ(cv::norm(swapped_right, left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(swapped_left, right, cv::NORM_INF), 0.0);

  EXPECT_THROW(StereoRectifier(RawRig(), 2.0), std::invalid_argument);
  StereoCalibration bad = RawRig();
  bad.left.fx_px = -1;
  EXPECT_THROW(StereoRectifier{bad}, std::invalid_argument);
}

// alpha = 0 keeps only valid pixels: every rectified border pixel sees inside the raw image.
// alpha = 1 keeps every raw pixel: every raw border pixel lands inside the rectified image.
// cv::stereoRectify sizes the view from a 9x9 grid of points undistorted with only 5
// fixed-point iterations, so the bound is 1 px, not exact.
TEST(StereoRectification, AlphaChoosesBetweenValidPixelsAndAllPixels) {
  const StereoCalibration rig = RawRig();
  const RectifiedStereo crop = ComputeRectification(rig, 0.0);
  const RectifiedStereo full = ComputeRectification(rig, 1.0);
  double worst_crop_px = 0;
  double worst_full_px = 0;
  auto outside_by = [](const Eigen::Vector2d& px) {
    return std::max({0.0, -px.x(), -px.y(), px.x() - (kWidth - 1), px.y() - (kHeight - 1)});
  };
  std::vector<Eigen::Vector2d> border;
  for (int u = 0; u < kWidth; u += 8) {
    border.emplace_back(u, 0);
    border.emplace_back(u, kHeight - 1);
  }
  for (int v = 0; v < kHeight; v += 8) {
    border.emplace_back(0, v);
    border.emplace_back(kWidth - 1, v);
  }
  for (const Eigen::Vector2d& px : border) {
    for (int side = 0; side < 2; ++side) {
      const std::optional<Eigen::Vector2d> raw =
          side == 0 ? crop.RawLeftPoint(px) : crop.RawRightPoint(px);
      ASSERT_TRUE(raw);
      worst_crop_px = std::max(worst_crop_px, outside_by(*raw));
      const std::optional<Eigen::Vector2d> rectified =
          side == 0 ? full.RectifyLeftPoint(px) : full.RectifyRightPoint(px);
      ASSERT_TRUE(rectified);
      worst_full_px = std::max(worst_full_px, outside_by(*rectified));
    }
  }
  EXPECT_LT(worst_crop_px, 1.0);
  EXPECT_LT(worst_full_px, 1.0);
  EXPECT_GT(crop.focal_px, full.focal_px);  // cropping zooms in
  std::cout << "[ measured ] alpha 0: rectified border sees outside the raw image by at most "
            << worst_crop_px << " px; alpha 1: raw border lands outside by at most "
            << worst_full_px << " px\n";
}

}  // namespace
}  // namespace toolframe::camera
