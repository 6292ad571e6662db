#include "toolframe/tactile/features.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace toolframe::tactile {
namespace {

double WrapHalfTurn(double a) {
  a = std::fmod(a, M_PI);
  if (a > M_PI / 2) a -= M_PI;
  if (a <= -M_PI / 2) a += M_PI;
  return a;
}

// Force-weighted central second moments of the tactels where `in(r, c)`: (mu20, mu02, mu11) over
// x = column, y = row, and the centroid.
struct Moments {
  double w = 0, x = 0, y = 0, xx = 0, yy = 0, xy = 0;
};

template <typename In>
Moments RegionMoments(const Image& p, In in) {
  Moments m;
  for (Eigen::Index r = 0; r < p.rows(); ++r)
    for (Eigen::Index c = 0; c < p.cols(); ++c) {
      if (!in(r, c)) continue;
      const double w = p(r, c);
      m.w += w;
      m.x += w * static_cast<double>(c);
      m.y += w * static_cast<double>(r);
    }
  if (!(m.w > 0)) return m;
  m.x /= m.w;
  m.y /= m.w;
  for (Eigen::Index r = 0; r < p.rows(); ++r)
    for (Eigen::Index c = 0; c < p.cols(); ++c) {
      if (!in(r, c)) continue;
      const double w = p(r, c), dx = static_cast<double>(c) - m.x,
                   dy = static_cast<double>(r) - m.y;
      m.xx += w * dx * dx;
      m.yy += w * dy * dy;
      m.xy += w * dx * dy;
    }
  m.xx /= m.w;
  m.yy /= m.w;
  m.xy /= m.w;
  return m;
}

// sqrt(lambda_1 / lambda_2) of the moments (the region's aspect ratio); large for a line one
// tactel wide (lambda_2 = 0 is capped at 1e-6 tactel^2).
double Elongation(const Moments& m) {
  const double mean = 0.5 * (m.xx + m.yy);
  const double half = std::sqrt(0.25 * (m.xx - m.yy) * (m.xx - m.yy) + m.xy * m.xy);
  const double l1 = mean + half, l2 = std::max(mean - half, 1e-6);
  return std::sqrt(l1 / l2);
}

double MomentAngle(const Moments& m) {
  return WrapHalfTurn(0.5 * std::atan2(2 * m.xy, m.xx - m.yy));
}

}  // namespace

ArrayFeatures ExtractFeatures(const Image& p, const ArrayGeometry& g, const FeatureOptions& o) {
  if (p.rows() != g.rows || p.cols() != g.cols)
    throw std::invalid_argument("ExtractFeatures: the image is " + std::to_string(p.rows()) + "x" +
                                std::to_string(p.cols()) + ", the sensor " +
                                std::to_string(g.rows) + "x" + std::to_string(g.cols));
  if (!p.allFinite()) throw std::invalid_argument("ExtractFeatures: a tactel value is not finite");
  if (o.connectivity != 4 && o.connectivity != 8)
    throw std::invalid_argument("ExtractFeatures: connectivity must be 4 or 8");
  ArrayFeatures f;
  cv::Mat1b mask(g.rows, g.cols);
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) mask(r, c) = p(r, c) > o.threshold_kpa ? 255 : 0;
  cv::Mat1i labels;
  cv::Mat stats, centroids;
  const int n =
      cv::connectedComponentsWithStats(mask, labels, stats, centroids, o.connectivity, CV_32S);
  f.regions = n - 1;
  if (n <= 1) return f;
  // R: the largest region (ties: the first label, OpenCV's raster order).
  int best = 1;
  for (int k = 2; k < n; ++k)
    if (stats.at<int>(k, cv::CC_STAT_AREA) > stats.at<int>(best, cv::CC_STAT_AREA)) best = k;
  const auto in = [&](Eigen::Index r, Eigen::Index c) {
    return labels(static_cast<int>(r), static_cast<int>(c)) == best;
  };
  const Moments m = RegionMoments(p, in);
  f.contact = true;
  f.area = stats.at<int>(best, cv::CC_STAT_AREA);
  f.force_n = m.w * 1e3 * g.TactelArea();  // kPa -> Pa, times the tactel's area
  f.pressure_kpa = m.w / f.area;
  f.cop_tactel = {m.x, m.y};
  f.cop_m = g.Position(m.y, m.x);
  f.elongation = Elongation(m);
  if (f.elongation < o.min_elongation) return f;
  cv::Mat1b region(g.rows, g.cols, uchar{0});
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c)
      if (labels(r, c) == best) region(r, c) = 255;
  std::vector<cv::Vec3f> lines;  // (rho, theta, votes)
  cv::HoughLines(region, lines, 1.0, o.hough_theta_step_deg * M_PI / 180.0,
                 std::max(1, o.min_line_tactels - 1));
  if (lines.empty()) return f;
  float top = 0;
  for (const cv::Vec3f& l : lines) top = std::max(top, l[2]);
  double cx = 0, cy = 0, rho = 0, theta = 0;
  for (const cv::Vec3f& l : lines) {
    if (l[2] < o.hough_vote_share * top) continue;
    if (l[2] == top && cx == 0 && cy == 0) {
      rho = l[0];
      theta = l[1];
    }
    // theta is the normal's angle (0: a vertical line): the line's direction is theta + pi/2.
    const double direction = static_cast<double>(l[1]) + M_PI / 2;
    cx += l[2] * std::cos(2 * direction);
    cy += l[2] * std::sin(2 * direction);
  }
  f.orientation_rad = WrapHalfTurn(0.5 * std::atan2(cy, cx));
  if (o.refine_orientation) {
    // The strongest line's tactels (within refine_band_tactels of it, in R): their
    // force-weighted principal axis, which resolves the angle far below the Hough bins
    // (docs/tactile.md).
    const double cs = std::cos(theta), sn = std::sin(theta);
    const Moments band = RegionMoments(p, [&](Eigen::Index r, Eigen::Index c) {
      return in(r, c) && std::abs(static_cast<double>(c) * cs + static_cast<double>(r) * sn -
                                  rho) <= o.refine_band_tactels;
    });
    if (band.w > 0 && Elongation(band) >= o.min_elongation) f.orientation_rad = MomentAngle(band);
  }
  return f;
}

std::optional<double> MomentOrientation(const Image& p, const FeatureOptions& o) {
  const Moments m =
      RegionMoments(p, [&](Eigen::Index r, Eigen::Index c) { return p(r, c) > o.threshold_kpa; });
  if (!(m.w > 0) || Elongation(m) < o.min_elongation) return std::nullopt;
  return MomentAngle(m);
}

MovingAverage::MovingAverage(int size, bool half_turn_angle)
    : size_(size), angle_(half_turn_angle) {
  if (size < 1) throw std::invalid_argument("MovingAverage: size must be >= 1");
}

double MovingAverage::Add(double value) {
  values_.push_back(value);
  if (static_cast<int>(values_.size()) > size_) values_.pop_front();
  if (!angle_) {
    double s = 0;
    for (double v : values_) s += v;
    return s / static_cast<double>(values_.size());
  }
  double cx = 0, cy = 0;
  for (double v : values_) {
    cx += std::cos(2 * v);
    cy += std::sin(2 * v);
  }
  return WrapHalfTurn(0.5 * std::atan2(cy, cx));
}

}  // namespace toolframe::tactile
