#include "toolframe/stereo_tip/stages.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "toolframe/core/numbers.h"

namespace toolframe::stereo_tip {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

bool Inside(const cv::Mat1b& mask, double x, double y) {
  const int ix = static_cast<int>(std::lround(x)), iy = static_cast<int>(std::lround(y));
  return ix >= 0 && iy >= 0 && ix < mask.cols && iy < mask.rows && mask(iy, ix) != 0;
}

}  // namespace

cv::Mat1f ComputeDisparity(const cv::Mat1b& left, const cv::Mat1b& right, const cv::Rect& roi,
                           double min_disparity_px, double max_disparity_px,
                           const DisparityOptions& options) {
  if (left.size() != right.size() || left.empty())
    throw std::invalid_argument("ComputeDisparity: the images must be non-empty and equal in size");
  if (options.downsample != 1 && options.downsample != 2)
    throw std::invalid_argument("ComputeDisparity: downsample must be 1 or 2");
  cv::Mat1f out(roi.size(), kNaN);
  const int s = options.downsample;
  // The strip of both images from roi.x - max_disparity (the right image's match of the ROI's
  // left edge) to the ROI's right edge; SGBM leaves its first min + num disparities columns
  // without a result, which is why the strip starts that far left.
  const int lo_d = std::max(0, static_cast<int>(std::floor(min_disparity_px / s)));
  int num = static_cast<int>(std::ceil(max_disparity_px / s)) - lo_d + 1;
  num = std::max(16, (num + 15) / 16 * 16);
  // Where the strip would start left of the image, both images are padded (replicated border):
  // SGBM's blind first columns then fall in the padding, and pixels whose match lies in the
  // image keep their disparity.
  const int want = roi.x - (lo_d + num) * s;
  const int pad = std::max(0, -want);
  const int x0 = std::max(0, want);
  const cv::Rect strip(x0, roi.y, roi.x + roi.width - x0, roi.height);
  cv::Mat l = left(strip), r = right(strip);
  if (pad > 0) {
    cv::copyMakeBorder(l, l, 0, 0, pad, 0, cv::BORDER_REPLICATE);
    cv::copyMakeBorder(r, r, 0, 0, pad, 0, cv::BORDER_REPLICATE);
  }
  if (s == 2) {
    cv::resize(l, l, {}, 0.5, 0.5, cv::INTER_AREA);
    cv::resize(r, r, {}, 0.5, 0.5, cv::INTER_AREA);
  }
  const int b = options.block_size;
  cv::Ptr<cv::StereoSGBM> sgbm = cv::StereoSGBM::create(
      lo_d, num, b, options.p1_per_channel_px * b * b, options.p2_per_channel_px * b * b,
      options.disp12_max_diff, 0, options.uniqueness_ratio, options.speckle_window,
      options.speckle_range,
      options.three_way ? cv::StereoSGBM::MODE_SGBM_3WAY : cv::StereoSGBM::MODE_SGBM);
  cv::Mat raw;  // CV_16S, disparity x 16
  sgbm->compute(l, r, raw);
  const int invalid = (lo_d - 1) * 16;
  for (int y = 0; y < roi.height; ++y) {
    const int sy = std::min(raw.rows - 1, y / s);
    for (int x = 0; x < roi.width; ++x) {
      const int sx = std::min(raw.cols - 1, (pad + roi.x - x0 + x) / s);
      const short d = raw.at<short>(sy, sx);
      if (d > invalid && d >= 0) out(y, x) = static_cast<float>(d) / 16.0f * static_cast<float>(s);
    }
  }
  return out;
}

cv::Mat1i SegmentByDepth(const cv::Mat1f& disparity, double jump_px, int gap_px, int* count) {
  // Union-find over 4-neighbours with a disparity step <= jump.
  const int w = disparity.cols, h = disparity.rows;
  std::vector<int> parent(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), -1);
  auto find = [&](int i) {
    while (parent[static_cast<std::size_t>(i)] != i) {
      parent[static_cast<std::size_t>(i)] =
          parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
      i = parent[static_cast<std::size_t>(i)];
    }
    return i;
  };
  auto unite = [&](int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
  };
  const float jump = static_cast<float>(jump_px);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (std::isnan(disparity(y, x))) continue;
      const int i = y * w + x;  // < 2^31: the window is at most an image
      parent[static_cast<std::size_t>(i)] = i;
    }
  }
  // Neighbours up to `gap_px` away are linked too (the forward half of the disc), so that a thin
  // structure whose disparity has holes (a drill bit) stays one region.
  std::vector<cv::Point> offsets;
  for (int dy = 0; dy <= gap_px; ++dy)
    for (int dx = -gap_px; dx <= gap_px; ++dx)
      if ((dy > 0 || dx > 0) && dx * dx + dy * dy <= gap_px * gap_px) offsets.emplace_back(dx, dy);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float d = disparity(y, x);
      if (std::isnan(d)) continue;
      for (const cv::Point& o : offsets) {
        const int xx = x + o.x, yy = y + o.y;
        if (xx < 0 || xx >= w || yy >= h) continue;
        const float e = disparity(yy, xx);
        // The allowed step grows with the distance: a sloped surface changes by more over more.
        if (!std::isnan(e) &&
            std::abs(e - d) <= jump * std::max(1.0f, std::hypot(float(o.x), float(o.y)) / 2.0f))
          unite(y * w + x, yy * w + xx);
      }
    }
  }
  cv::Mat1i labels(h, w, 0);
  std::vector<int> label_of(parent.size(), 0);
  int n = 0;
  for (int i = 0; i < w * h; ++i) {
    if (parent[static_cast<std::size_t>(i)] < 0) continue;
    const int root = find(i);
    int& l = label_of[static_cast<std::size_t>(root)];
    if (l == 0) l = ++n;
    labels(i / w, i % w) = l;
  }
  if (count) *count = n;
  return labels;
}

cv::Mat1b PickToolRegion(const cv::Mat1i& labels, int count, const cv::Mat1f& disparity,
                         const cv::Point& roi_origin, const Eigen::Matrix4d& q,
                         const Eigen::Vector3d& hand, const Eigen::Vector3d& target,
                         double hand_reach_m, double target_radius_m, int min_pixels,
                         RegionChoice* choice) {
  const std::size_t n = static_cast<std::size_t>(count) + 1;
  std::vector<std::vector<float>> to_hand(n), to_target(n);
  std::vector<int> near_target(n, 0);
  for (int y = 0; y < labels.rows; ++y) {
    for (int x = 0; x < labels.cols; ++x) {
      const int l = labels(y, x);
      if (l <= 0) continue;
      const std::size_t k = static_cast<std::size_t>(l);
      const Eigen::Vector4d h =
          q * Eigen::Vector4d(x + roi_origin.x, y + roi_origin.y, disparity(y, x), 1.0);
      if (!(h(3) > 0)) continue;
      const Eigen::Vector3d p = h.head<3>() / h(3);
      to_hand[k].push_back(static_cast<float>((p - hand).norm()));
      const double t = (p - target).norm();
      to_target[k].push_back(static_cast<float>(t));
      near_target[k] += t < target_radius_m ? 1 : 0;
    }
  }
  // Robust extremes: the 5th percentile of a region's distances (a few stray disparities do not
  // count).
  auto p05 = [](std::vector<float>& d) {
    const auto it = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 20);
    std::nth_element(d.begin(), it, d.end());
    return static_cast<double>(*it);
  };
  int chosen = 0;
  double best = std::numeric_limits<double>::infinity(), best_hand = 0.0;
  for (int l = 1; l <= count; ++l) {
    const std::size_t k = static_cast<std::size_t>(l);
    if (static_cast<int>(to_hand[k].size()) < min_pixels) continue;
    // The target's own block, when its face near the target has disparities: a share of its
    // points on the target.
    if (near_target[k] > static_cast<int>(to_hand[k].size()) / 5) continue;
    const double hand_distance = p05(to_hand[k]);
    const double target_distance = p05(to_target[k]);
    if (std::getenv("TOOLFRAME_DEBUG_REGIONS")) {
      std::fprintf(stderr,
                   "region %d: %zu px, %d near target, hand p05 %.3f m, target p05 %.3f m\n", l,
                   to_hand[k].size(), near_target[k], hand_distance, target_distance);
    }
    // Of the regions reaching the hand, the one best bridging hand and target (the least sum of
    // the two distances): the tool runs from the hand to its tip next to the target, while the
    // target's block touches only the target and a piece of the hand or clutter only the hand.
    if (hand_distance <= hand_reach_m && hand_distance + target_distance < best) {
      best = hand_distance + target_distance;
      best_hand = hand_distance;
      chosen = l;
    }
  }
  cv::Mat1b mask(labels.size(), uchar(0));
  if (chosen == 0) return mask;
  if (choice) {
    choice->label = chosen;
    choice->hand_distance_m = best_hand;
  }
  mask.setTo(255, labels == chosen);
  return mask;
}

std::vector<cv::Point> BoundaryPixels(const cv::Mat1b& mask) {
  std::vector<cv::Point> out;
  for (int y = 0; y < mask.rows; ++y) {
    for (int x = 0; x < mask.cols; ++x) {
      if (!mask(y, x)) continue;
      if (x == 0 || y == 0 || x == mask.cols - 1 || y == mask.rows - 1 || !mask(y, x - 1) ||
          !mask(y, x + 1) || !mask(y - 1, x) || !mask(y + 1, x)) {
        out.emplace_back(x, y);
      }
    }
  }
  return out;
}

cv::Point NearestPixel(const std::vector<cv::Point>& pixels, const Eigen::Vector2d& to_px) {
  double best = std::numeric_limits<double>::infinity();
  cv::Point nearest;
  for (const cv::Point& p : pixels) {
    const double d = (Eigen::Vector2d(p.x, p.y) - to_px).squaredNorm();
    if (d < best) {
      best = d;
      nearest = p;
    }
  }
  return nearest;
}

bool SegmentInside(const cv::Mat1b& mask, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const double length = (b - a).norm();
  const int steps = std::max(1, static_cast<int>(std::ceil(length * 2.0)));
  for (int i = 0; i <= steps; ++i) {
    const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(i) / steps);
    if (!Inside(mask, p.x(), p.y())) return false;
  }
  return true;
}

std::optional<TipAndAxis> FindTipAndAxis(const cv::Mat1b& mask, const Eigen::Vector2d& target_px) {
  const std::vector<cv::Point> boundary = BoundaryPixels(mask);
  if (boundary.empty()) return std::nullopt;
  TipAndAxis out;
  const cv::Point tip = NearestPixel(boundary, target_px);
  out.tip_px = Eigen::Vector2d(tip.x, tip.y);
  // Longest inside line, longest candidates first (most boundary points are far shorter).
  std::vector<std::pair<double, Eigen::Vector2d>> candidates;
  candidates.reserve(boundary.size());
  for (const cv::Point& p : boundary) {
    const Eigen::Vector2d q(p.x, p.y);
    candidates.emplace_back((q - out.tip_px).norm(), q);
  }
  std::sort(candidates.begin(), candidates.end(),
            [](const auto& a, const auto& b) { return a.first > b.first; });
  for (const auto& [length, q] : candidates) {
    if (length <= 2.0) break;
    if (SegmentInside(mask, out.tip_px, q)) {
      out.length_px = length;
      out.direction = (q - out.tip_px) / length;
      return out;
    }
  }
  return std::nullopt;
}

SecondPoint FindSecondPoint(const cv::Mat1b& mask, const TipAndAxis& axis, double min_distance_px) {
  const Eigen::Vector2d n(-axis.direction.y(), axis.direction.x());
  SecondPoint best;
  double width = 1.0;  // the tight rectangle's width so far (at least one pixel)
  const int steps = static_cast<int>(std::floor(axis.length_px));
  for (int t = 1; t <= steps; ++t) {
    const Eigen::Vector2d c = axis.tip_px + axis.direction * t;
    // The mask's cross-section through the axis point, both sides.
    double lo = 0.0, hi = 0.0;
    while (lo > -400 && Inside(mask, c.x() + n.x() * (lo - 0.5), c.y() + n.y() * (lo - 0.5)))
      lo -= 0.5;
    while (hi < 400 && Inside(mask, c.x() + n.x() * (hi + 0.5), c.y() + n.y() * (hi + 0.5)))
      hi += 0.5;
    width = std::max(width, hi - lo + 1.0);
    const double aspect = t / width;
    if (t >= min_distance_px && aspect > best.aspect_ratio) {
      best.px = c;
      best.distance_px = t;
      best.width_px = width;
      best.aspect_ratio = aspect;
    }
  }
  return best;
}

std::optional<Eigen::Vector2d> DisparityAlongAxis(const cv::Mat1f& disparity, const cv::Mat1b& mask,
                                                  const TipAndAxis& axis, double length_px) {
  const Eigen::Vector2d n(-axis.direction.y(), axis.direction.x());
  std::vector<Eigen::Vector2d> samples;  // (t, d)
  for (double t = 0.0; t <= length_px; t += 1.0) {
    std::vector<double> values;
    for (int k = -1; k <= 1; ++k) {
      const Eigen::Vector2d p = axis.tip_px + axis.direction * t + n * k;
      const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
      if (x < 0 || y < 0 || x >= disparity.cols || y >= disparity.rows || !mask(y, x)) continue;
      if (!std::isnan(disparity(y, x))) values.push_back(disparity(y, x));
    }
    if (!values.empty()) samples.emplace_back(t, UpperMedian(values));
  }
  std::vector<bool> keep(samples.size(), true);
  Eigen::Vector2d line = Eigen::Vector2d::Zero();
  for (int round = 0; round < 3; ++round) {
    Eigen::Matrix2d a = Eigen::Matrix2d::Zero();
    Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
    int used = 0;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (!keep[i]) continue;
      const Eigen::Vector2d row(1.0, samples[i].x());
      a += row * row.transpose();
      rhs += row * samples[i].y();
      ++used;
    }
    if (used < 5) return std::nullopt;
    line = a.ldlt().solve(rhs);
    if (round == 2) break;
    std::vector<double> residuals;
    for (std::size_t i = 0; i < samples.size(); ++i)
      if (keep[i])
        residuals.push_back(std::abs(samples[i].y() - line(0) - line(1) * samples[i].x()));
    const double mad = std::max(0.1, UpperMedian(residuals));
    for (std::size_t i = 0; i < samples.size(); ++i)
      keep[i] = std::abs(samples[i].y() - line(0) - line(1) * samples[i].x()) <= 3.0 * 1.4826 * mad;
  }
  return line;
}

}  // namespace toolframe::stereo_tip
