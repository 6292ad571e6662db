#include "toolframe/stereo_tip/stages.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "toolframe/core/numbers.h"
#include "toolframe/dataset/hand.h"

namespace toolframe::stereo_tip {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

bool Inside(const cv::Mat1b& mask, double x, double y) {
  const int ix = static_cast<int>(std::lround(x)), iy = static_cast<int>(std::lround(y));
  return ix >= 0 && iy >= 0 && ix < mask.cols && iy < mask.rows && mask(iy, ix) != 0;
}

// Bilinear grey value at (x, y); false outside the image.
bool Sample(const cv::Mat1b& image, double x, double y, double* value) {
  if (!(x >= 0.0 && y >= 0.0 && x <= image.cols - 1.0 && y <= image.rows - 1.0)) return false;
  const int x0 = std::min(static_cast<int>(x), image.cols - 2 < 0 ? 0 : image.cols - 2);
  const int y0 = std::min(static_cast<int>(y), image.rows - 2 < 0 ? 0 : image.rows - 2);
  const double fx = x - x0, fy = y - y0;
  const int x1 = std::min(x0 + 1, image.cols - 1), y1 = std::min(y0 + 1, image.rows - 1);
  *value = (1 - fy) * ((1 - fx) * image(y0, x0) + fx * image(y0, x1)) +
           fy * ((1 - fx) * image(y1, x0) + fx * image(y1, x1));
  return true;
}

// The grey profile across the line at base + t u (along the unit normal n, at s = from - 1 ..
// to + 1 px, each the mean over the cross-sections t - along .. t + along) and its slope |dg/ds|
// by central differences at s = from..to, in (*slope)[s - from + 1] (the two end entries 0); the
// largest slope in *strongest. False where a sample leaves the image. Shared by step 5c's and
// step 5e's edge searches.
bool ProfileSlope(const cv::Mat1b& grey, const Eigen::Vector2d& base, double t,
                  const Eigen::Vector2d& u, const Eigen::Vector2d& n, int from, int to, int along,
                  std::vector<double>* slope, double* strongest) {
  const std::size_t size = static_cast<std::size_t>(to - from + 3);
  std::vector<double> g(size);
  for (int s = from - 1; s <= to + 1; ++s) {
    double sum = 0.0;
    for (int a = -along; a <= along; ++a) {
      const Eigen::Vector2d q = base + (t + a) * u + s * n;
      double v = 0.0;
      if (!Sample(grey, q.x(), q.y(), &v)) return false;
      sum += v;
    }
    g[static_cast<std::size_t>(s - from + 1)] = sum / (2.0 * along + 1.0);
  }
  slope->assign(size, 0.0);
  *strongest = 0.0;
  for (std::size_t k = 1; k + 1 < size; ++k) {
    (*slope)[k] = 0.5 * std::abs(g[k + 1] - g[k - 1]);
    *strongest = std::max(*strongest, (*slope)[k]);
  }
  return true;
}

// The mask's contiguous run through c along the normal n: its ends lo <= 0 <= hi (half pixels).
void CrossSection(const cv::Mat1b& mask, const Eigen::Vector2d& c, const Eigen::Vector2d& n,
                  double* lo, double* hi) {
  *lo = 0.0;
  *hi = 0.0;
  while (*lo > -400 && Inside(mask, c.x() + n.x() * (*lo - 0.5), c.y() + n.y() * (*lo - 0.5)))
    *lo -= 0.5;
  while (*hi < 400 && Inside(mask, c.x() + n.x() * (*hi + 0.5), c.y() + n.y() * (*hi + 0.5)))
    *hi += 0.5;
}

// Least squares y = a + b x over the samples (x, y), refitted `rejections` times without those
// farther than 3 MAD-sigma (the MAD at least min_mad); nullopt with fewer than 5 samples kept.
std::optional<Eigen::Vector2d> RobustLineFit(const std::vector<Eigen::Vector2d>& samples,
                                             int rejections, double min_mad) {
  std::vector<bool> keep(samples.size(), true);
  Eigen::Vector2d line = Eigen::Vector2d::Zero();
  for (int round = 0;; ++round) {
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
    if (round == rejections) return line;
    std::vector<double> residuals;
    for (std::size_t i = 0; i < samples.size(); ++i)
      if (keep[i])
        residuals.push_back(std::abs(samples[i].y() - line(0) - line(1) * samples[i].x()));
    const double mad = std::max(min_mad, UpperMedian(residuals));
    for (std::size_t i = 0; i < samples.size(); ++i)
      keep[i] = std::abs(samples[i].y() - line(0) - line(1) * samples[i].x()) <= 3.0 * 1.4826 * mad;
  }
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

double ImageWidthInRun(const cv::Mat1b& grey, const Eigen::Vector2d& c, const Eigen::Vector2d& n,
                       double lo, double hi) {
  const int a = static_cast<int>(std::floor(lo)) - 3, b = static_cast<int>(std::ceil(hi)) + 3;
  std::vector<double> slope;
  double strongest = 0.0;
  if (!ProfileSlope(grey, c, 0.0, Eigen::Vector2d::Zero(), n, a + 1, b - 1, 0, &slope, &strongest))
    return -1.0;
  const double edge = std::max(8.0, 0.4 * strongest);
  int first = -1, last = -1;
  for (std::size_t k = 2; k + 2 < slope.size(); ++k) {
    if (slope[k] >= edge && slope[k] >= slope[k - 1] && slope[k] >= slope[k + 1]) {
      if (first < 0) first = static_cast<int>(k);
      last = static_cast<int>(k);
    }
  }
  return first >= 0 && last - first >= 2 ? last - first : -1.0;
}

std::vector<SecondPoint> SecondPointCandidates(const cv::Mat1b& mask, const TipAndAxis& axis,
                                               double min_distance_px, const cv::Mat1b* grey) {
  const Eigen::Vector2d n(-axis.direction.y(), axis.direction.x());
  const int steps = static_cast<int>(std::floor(axis.length_px));
  // The mask's cross-section through each axis point, both sides.
  std::vector<double> raw(static_cast<std::size_t>(steps + 1), 1.0);
  for (int t = 1; t <= steps; ++t) {
    const Eigen::Vector2d c = axis.tip_px + axis.direction * t;
    double lo = 0.0, hi = 0.0;
    CrossSection(mask, c, n, &lo, &hi);
    raw[static_cast<std::size_t>(t)] = hi - lo + 1.0;
    if (grey) {
      const double w = ImageWidthInRun(*grey, c, n, lo, hi);
      if (w > 0)
        raw[static_cast<std::size_t>(t)] = std::min(raw[static_cast<std::size_t>(t)], w + 1.0);
    }
  }
  std::vector<SecondPoint> curve;
  double width = 1.0;  // the tight rectangle's width so far (at least one pixel)
  for (int t = 1; t <= steps; ++t) {
    width = std::max(width, raw[static_cast<std::size_t>(t)]);
    SecondPoint p;
    p.px = axis.tip_px + axis.direction * t;
    p.distance_px = t;
    p.width_px = width;
    p.aspect_ratio = t / width;
    curve.push_back(p);
  }
  // The local maxima of the ratio (the last location before each widening), largest first.
  std::vector<SecondPoint> out;
  for (std::size_t i = 0; i < curve.size(); ++i) {
    if (curve[i].distance_px < min_distance_px) continue;
    const bool last = i + 1 == curve.size();
    if (last || curve[i + 1].aspect_ratio < curve[i].aspect_ratio) out.push_back(curve[i]);
  }
  std::stable_sort(out.begin(), out.end(), [](const SecondPoint& a, const SecondPoint& b) {
    return a.aspect_ratio > b.aspect_ratio;
  });
  return out;
}

SecondPoint FindSecondPoint(const cv::Mat1b& mask, const TipAndAxis& axis, double min_distance_px,
                            const cv::Mat1b* grey) {
  const std::vector<SecondPoint> candidates =
      SecondPointCandidates(mask, axis, min_distance_px, grey);
  return candidates.empty() ? SecondPoint{} : candidates.front();
}

TipAndAxis CentreLineAxis(const cv::Mat1b& mask, const TipAndAxis& axis, double length_px) {
  const Eigen::Vector2d n(-axis.direction.y(), axis.direction.x());
  // (t, offset of the cross-section's centre across the axis)
  std::vector<Eigen::Vector2d> samples;
  for (int t = 1; t <= static_cast<int>(std::floor(length_px)); ++t) {
    const Eigen::Vector2d c = axis.tip_px + axis.direction * t;
    if (!Inside(mask, c.x(), c.y())) continue;
    double lo = 0.0, hi = 0.0;
    CrossSection(mask, c, n, &lo, &hi);
    samples.emplace_back(t, 0.5 * (lo + hi));
  }
  if (samples.size() < 5) return axis;
  // A line offset(t) = a + b t through the centres, with one round of rejection beyond 3 MAD (a
  // blob on one side of the bit).
  const std::optional<Eigen::Vector2d> fit = RobustLineFit(samples, 1, 0.25);
  if (!fit) return axis;
  const Eigen::Vector2d& line = *fit;
  TipAndAxis out = axis;
  out.direction = (axis.direction + line(1) * n).normalized();
  // The tip stays where it is along the axis, moved across onto the centre line.
  out.tip_px = axis.tip_px + line(0) * n;
  return out;
}

double WalkAlongAxis(const cv::Mat1b& mask, const TipAndAxis& axis, int tolerance_px) {
  const Eigen::Vector2d n(-axis.direction.y(), axis.direction.x());
  const int limit = mask.rows + mask.cols;
  int last = 0, misses = 0;
  for (int t = 1; t <= limit; ++t) {
    const Eigen::Vector2d c = axis.tip_px + axis.direction * t;
    bool near = false;
    for (int k = -tolerance_px; k <= tolerance_px && !near; ++k)
      near = Inside(mask, c.x() + k * n.x(), c.y() + k * n.y());
    if (near) {
      last = t;
      misses = 0;
    } else if (++misses > 1) {
      break;
    }
  }
  return last;
}

void RefineAxis(const cv::Mat1b& mask, int walk_tolerance_px, double walk_min_row_angle_deg,
                TipAndAxis* axis, SecondPoint* second, const cv::Mat1b* grey) {
  for (int round = 0; round < 4; ++round) {
    const TipAndAxis refined = CentreLineAxis(mask, *axis, second->distance_px);
    axis->tip_px = refined.tip_px;
    axis->direction = refined.direction;
    if (walk_tolerance_px <= 0 || round == 3) break;
    if (std::abs(axis->direction.y()) < std::sin(walk_min_row_angle_deg * M_PI / 180.0)) break;
    TipAndAxis walked = *axis;
    walked.length_px = WalkAlongAxis(mask, *axis, walk_tolerance_px);
    if (walked.length_px <= second->distance_px + 1.0) break;
    const SecondPoint further = FindSecondPoint(mask, walked, 6.0, grey);
    if (further.distance_px <= second->distance_px + 1.0) break;
    *second = further;
    axis->length_px = walked.length_px;
  }
  second->px = axis->tip_px + axis->direction * second->distance_px;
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
  return RobustLineFit(samples, 2, 0.1);
}

std::optional<SecondPoint> BitEndFromImage(const cv::Mat1b& grey, const TipAndAxis& axis,
                                           double max_distance_px, const BitEndOptions& o) {
  const Eigen::Vector2d u = axis.direction, n(-u.y(), u.x());
  const int S = o.half_profile_px;
  const int T = static_cast<int>(std::floor(max_distance_px));
  std::vector<double> width;  // width[t - 1], t = 1..; ends where the profile leaves the image
  width.reserve(static_cast<std::size_t>(T));
  std::vector<double> slope;  // |dg/ds| at s = -S..S, index s + S + 1
  for (int t = 1; t <= T; ++t) {
    double strongest = 0.0;
    if (!ProfileSlope(grey, axis.tip_px, t, u, n, -S, S, 1, &slope, &strongest)) break;
    const double edge = std::max(o.min_edge_grey, o.edge_fraction * strongest);
    // The nearest edge on each side: a local maximum of the slope of at least `edge`.
    auto nearest = [&](int sign) {
      for (int s = 1; s < S; ++s) {
        const std::size_t k = static_cast<std::size_t>(sign * s + S + 1);
        if (slope[k] >= edge && slope[k] >= slope[k - 1] && slope[k] >= slope[k + 1]) {
          // Sub-pixel: the vertex of the parabola through the peak and its neighbours.
          const double curvature = slope[k - 1] - 2.0 * slope[k] + slope[k + 1];
          const double offset =
              curvature < 0.0 ? 0.5 * (slope[k - 1] - slope[k + 1]) / curvature : 0.0;
          return s + sign * offset;
        }
      }
      return static_cast<double>(S);
    };
    width.push_back(nearest(1) + nearest(-1));
  }
  if (width.size() < 8) return std::nullopt;
  // A 5-step median against clutter crossing the bit, then the paper's tight rectangle.
  std::optional<SecondPoint> best;
  double rectangle = 1.0;
  for (std::size_t i = 0; i < width.size(); ++i) {
    std::vector<double> window;
    for (std::size_t k = i >= 2 ? i - 2 : 0; k <= std::min(width.size() - 1, i + 2); ++k)
      window.push_back(width[k]);
    rectangle = std::max(rectangle, UpperMedian(window));
    const double t = static_cast<double>(i + 1);
    if (t < 6.0) continue;
    if (!best || t / rectangle > best->aspect_ratio) {
      SecondPoint p;
      p.distance_px = t;
      p.width_px = rectangle;
      p.aspect_ratio = t / rectangle;
      p.px = axis.tip_px + u * t;
      best = p;
    }
  }
  return best;
}

namespace {

// One ray of ExtendAlongBit, in whole-image pixels.
struct RayScan {
  const cv::Mat1b& left;
  const cv::Mat1b& right;
  const cv::Mat1f& disparity;  // SGBM's, over the window at `origin`
  const cv::Mat1b& region;     // the depth region, the window's
  const Eigen::Vector2d origin;
  const BitExtensionOptions& o;

  // SGBM's disparity at whole-image p (NaN outside the window or where it has none).
  float Sgbm(const Eigen::Vector2d& p) const {
    const int x = static_cast<int>(std::lround(p.x() - origin.x())),
              y = static_cast<int>(std::lround(p.y() - origin.y()));
    if (x < 0 || y < 0 || x >= disparity.cols || y >= disparity.rows) return kNaN;
    return disparity(y, x);
  }

  // The matching patch trails the step: along -4..0 (so a step on the bit means the bit reaches
  // it), 3 across; the contrast uses the last two cross-sections.
  static constexpr int kTrail = 4, kAcross = 1;

  // Mean |left - right| of the patch at disparity d; < 0 when a sample leaves an image.
  double Cost(const Eigen::Vector2d& p, const Eigen::Vector2d& u, const Eigen::Vector2d& n,
              double d) const {
    double sum = 0.0;
    int count = 0;
    for (int a = -kTrail; a <= 0; ++a) {
      for (int c = -kAcross; c <= kAcross; ++c) {
        const Eigen::Vector2d q = p + a * u + c * n;
        double l = 0, r = 0;
        if (!Sample(left, q.x(), q.y(), &l) || !Sample(right, q.x() - d, q.y(), &r)) return -1.0;
        sum += std::abs(l - r);
        ++count;
      }
    }
    return sum / count;
  }

  // Mean of the left image over the last two cross-sections at `across` .. `across` + `width`
  // - 1 px from the ray (negative: the other side); false outside the image.
  bool Mean(const Eigen::Vector2d& p, const Eigen::Vector2d& u, const Eigen::Vector2d& n, int from,
            int to, double* mean) const {
    double sum = 0.0;
    int count = 0;
    for (int a = -1; a <= 0; ++a) {
      for (int c = from; c <= to; ++c) {
        double v = 0;
        const Eigen::Vector2d q = p + a * u + c * n;
        if (!Sample(left, q.x(), q.y(), &v)) return false;
        sum += v;
        ++count;
      }
    }
    *mean = sum / count;
    return true;
  }

  // The centre's contrast against the background: over flanks 3-4, 5-6 and 8-9 px out, the
  // largest of the smaller difference to the two sides; *offset the flank's inner edge.
  double Contrast(const Eigen::Vector2d& p, const Eigen::Vector2d& u, const Eigen::Vector2d& n,
                  double* centre, int* offset) const {
    if (!Mean(p, u, n, -kAcross, kAcross, centre)) return 0.0;
    double best = 0.0;
    *offset = 3;
    for (const int k : {3, 5, 8}) {
      double a = 0, b = 0;
      if (!Mean(p, u, n, k, k + 1, &a) || !Mean(p, u, n, -k - 1, -k, &b)) continue;
      const double c = std::min(std::abs(*centre - a), std::abs(*centre - b));
      if (c > best) {
        best = c;
        *offset = k;
      }
    }
    return best;
  }

  struct Result {
    double end_s = 0.0;  // the last step on the bit
    int on = 0, steps = 0;
    double cost_sum = 0.0;
    std::vector<Eigen::Vector3d> samples;  // whole-image x, y, disparity
  };

  Result Run(const Eigen::Vector2d& start, const Eigen::Vector2d& u, double d0) const {
    const Eigen::Vector2d n(-u.y(), u.x());
    const bool along_rows = std::abs(u.y()) < std::sin(20.0 * M_PI / 180.0);
    Result r;
    double d_prev = d0;
    int gap = 0;
    std::vector<double> centres, contrasts;
    for (int s = 1; s <= static_cast<int>(o.max_length_px); ++s) {
      const Eigen::Vector2d p = start + s * u;
      // The ray explores beyond the region only (inside it, it would match the chuck).
      if (Inside(region, p.x() - origin.x(), p.y() - origin.y())) break;
      bool on = false;
      int offset = 3;
      double centre = 0.0;
      const double contrast = Contrast(p, u, n, &centre, &offset);
      double best = -1.0, best_d = d_prev;
      if (contrast >= o.min_contrast_grey) on = true;
      // The bit's own appearance: once three steps are on it, the centre stays near their
      // median (the target or clutter at the bit's depth beyond the tip looks different).
      if (on && centres.size() >= 3) {
        const double ref = UpperMedian(centres), ref_contrast = UpperMedian(contrasts);
        on = std::abs(centre - ref) <= std::max(o.appearance_grey, 0.5 * ref_contrast);
      }
      if (on) {
        on = false;
        for (double dd = -1.0; dd <= 1.0 + 1e-9; dd += 0.5) {
          const double c = Cost(p, u, n, d_prev + dd);
          if (c >= 0 && (best < 0 || c < best)) {
            best = c;
            best_d = d_prev + dd;
          }
        }
        if (best >= 0 && best <= o.max_cost_grey) {
          on = true;
          // SGBM's own disparity here is the other explanation: where it disagrees, the bit's
          // match must be clearly better than SGBM's (SGBM gives a lost bit the background's
          // disparity, which mismatches it; on the background beyond a tip it is the better
          // match). Along the rows without SGBM's disparity nothing tells the depths apart.
          const float sgbm = Sgbm(p);
          if (!std::isnan(sgbm) && std::abs(sgbm - best_d) > 2.0) {
            const double c = Cost(p, u, n, sgbm);
            on = c >= 0 && best <= o.distinct_ratio * c;
          } else if (std::isnan(sgbm) && along_rows) {
            on = false;
          }
          if (on && !along_rows) {
            const double shift = offset + 1.0;
            const double a = Cost(p, u, n, best_d - shift), b = Cost(p, u, n, best_d + shift);
            double off = -1.0;
            if (a >= 0) off = a;
            if (b >= 0) off = off < 0 ? b : std::min(off, b);
            on = off >= 0 && best <= o.distinct_ratio * off;
          }
        }
      }
      if (on) {
        gap = 0;
        ++r.on;
        r.cost_sum += best;
        r.end_s = s;
        d_prev = best_d;
        centres.push_back(centre);
        contrasts.push_back(contrast);
        r.samples.emplace_back(p.x(), p.y(), best_d);
      } else if (++gap > o.max_gap_steps) {
        break;
      }
    }
    r.steps = static_cast<int>(std::lround(r.end_s));
    return r;
  }
};

}  // namespace

std::optional<BitExtension> ExtendAlongBit(const cv::Mat1b& left, const cv::Mat1b& right,
                                           const cv::Point& roi_origin, const cv::Mat1b& region,
                                           const cv::Mat1f& disparity,
                                           const Eigen::Vector2d& target_px,
                                           const BitExtensionOptions& o) {
  if (left.size() != right.size() || region.size() != disparity.size())
    throw std::invalid_argument("ExtendAlongBit: image sizes differ");
  const std::vector<cv::Point> boundary = BoundaryPixels(region);
  if (boundary.empty()) return std::nullopt;
  const cv::Point end = NearestPixel(boundary, target_px);
  const Eigen::Vector2d end_px(end.x, end.y);
  // Where the bit may leave: around the region's local direction at its end (the principal axis
  // of its pixels within 15 px: the bit's visible part, or the chuck), around the whole region's
  // axis (handle and chuck), and towards the target; each pointing out of the region.
  auto principal = [&](int radius, Eigen::Vector2d* axis) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    std::vector<Eigen::Vector2d> near;
    const int r = radius > 0 ? radius : std::max(region.rows, region.cols);
    for (int y = std::max(0, end.y - r); y <= std::min(region.rows - 1, end.y + r); ++y) {
      for (int x = std::max(0, end.x - r); x <= std::min(region.cols - 1, end.x + r); ++x) {
        if (!region(y, x)) continue;
        const Eigen::Vector2d p(x, y);
        if (radius > 0 && (p - end_px).norm() > radius) continue;
        near.push_back(p);
        mean += p;
      }
    }
    if (near.size() < 5) return false;
    mean /= static_cast<double>(near.size());
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const Eigen::Vector2d& p : near) cov += (p - mean) * (p - mean).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
    if (eig.eigenvalues()(1) < 1.5 * eig.eigenvalues()(0)) return false;  // no direction
    *axis = eig.eigenvectors().col(1);
    if (axis->dot(end_px - mean) < 0) *axis = -*axis;
    return true;
  };
  std::vector<double> bases;
  Eigen::Vector2d axis;
  if (principal(15, &axis)) bases.push_back(std::atan2(axis.y(), axis.x()));
  if (principal(0, &axis)) bases.push_back(std::atan2(axis.y(), axis.x()));
  if ((target_px - end_px).norm() > 1.0)
    bases.push_back(std::atan2(target_px.y() - end_px.y(), target_px.x() - end_px.x()));
  std::vector<double> start_disparities;
  for (int y = std::max(0, end.y - 6); y <= std::min(region.rows - 1, end.y + 6); ++y)
    for (int x = std::max(0, end.x - 6); x <= std::min(region.cols - 1, end.x + 6); ++x)
      if (region(y, x) && !std::isnan(disparity(y, x)) &&
          (Eigen::Vector2d(x, y) - end_px).norm() <= 6.0)
        start_disparities.push_back(disparity(y, x));
  if (bases.empty() || start_disparities.empty()) return std::nullopt;
  const double d0 = UpperMedian(start_disparities);
  // The angles searched: the union of the cones, on the angle_step grid.
  std::vector<double> angles;
  const int half = static_cast<int>(std::floor(o.cone_deg / o.angle_step_deg));
  for (const double base : bases) {
    for (int k = -half; k <= half; ++k) {
      const double a = base + k * o.angle_step_deg * M_PI / 180.0;
      bool seen = false;
      for (const double b : angles)
        if (std::abs(std::remainder(a - b, 2 * M_PI)) < 0.5 * o.angle_step_deg * M_PI / 180.0)
          seen = true;
      if (!seen) angles.push_back(a);
    }
  }

  const RayScan scan{left, right, disparity, region, Eigen::Vector2d(roi_origin.x, roi_origin.y),
                     o};
  const Eigen::Vector2d origin(roi_origin.x, roi_origin.y);
  std::optional<BitExtension> best;
  double best_cost = 0.0;
  for (const cv::Point& b : boundary) {
    const Eigen::Vector2d start(b.x, b.y);
    if ((start - end_px).norm() > o.start_radius_px) continue;
    for (const double angle : angles) {
      const Eigen::Vector2d u(std::cos(angle), std::sin(angle));
      const RayScan::Result r = scan.Run(start + origin, u, d0);
      if (r.end_s < o.min_run_px || r.on < 0.7 * r.steps) continue;
      const double cost = r.cost_sum / r.on;
      if (best && (r.end_s < best->length_px || (r.end_s == best->length_px && cost >= best_cost)))
        continue;
      BitExtension e;
      e.start_px = start;
      e.end_px = start + r.end_s * u;
      e.length_px = r.end_s;
      for (const Eigen::Vector3d& s : r.samples)
        e.samples.emplace_back(s.x() - origin.x(), s.y() - origin.y(), s.z());
      best = std::move(e);
      best_cost = cost;
    }
  }
  return best;
}

void DrawExtension(const BitExtension& extension, int reach_px, cv::Mat1b* contour,
                   cv::Mat1f* disparity) {
  if (contour->size() != disparity->size())
    throw std::invalid_argument("DrawExtension: image sizes differ");
  const cv::Mat1b region = contour->clone();
  for (const Eigen::Vector3d& s : extension.samples) {
    const cv::Point c(static_cast<int>(std::lround(s.x())), static_cast<int>(std::lround(s.y())));
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const cv::Point q = c + cv::Point(dx, dy);
        if (q.x < 0 || q.y < 0 || q.x >= contour->cols || q.y >= contour->rows) continue;
        (*contour)(q) = 255;
        (*disparity)(q) = static_cast<float>(s.z());
      }
  }
  cv::line(*contour, cv::Point2d(extension.start_px.x(), extension.start_px.y()),
           cv::Point2d(extension.end_px.x(), extension.end_px.y()), 255, 3);
  if (extension.samples.empty()) return;
  // The corridor: every pixel outside the region within reach_px of the segment.
  const Eigen::Vector2d a = extension.start_px, b = extension.end_px, ab = b - a;
  const double len2 = std::max(1e-9, ab.squaredNorm());
  const int x0 = std::max(0, static_cast<int>(std::floor(std::min(a.x(), b.x()) - reach_px))),
            x1 = std::min(contour->cols - 1,
                          static_cast<int>(std::ceil(std::max(a.x(), b.x()) + reach_px))),
            y0 = std::max(0, static_cast<int>(std::floor(std::min(a.y(), b.y()) - reach_px))),
            y1 = std::min(contour->rows - 1,
                          static_cast<int>(std::ceil(std::max(a.y(), b.y()) + reach_px)));
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      if (region(y, x)) continue;
      const Eigen::Vector2d p(x, y);
      const double along = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
      if ((a + along * ab - p).norm() > reach_px) continue;
      const Eigen::Vector3d* nearest = &extension.samples.front();
      double best = std::numeric_limits<double>::infinity();
      for (const Eigen::Vector3d& s : extension.samples) {
        const double dist = (s.head<2>() - p).squaredNorm();
        if (dist < best) {
          best = dist;
          nearest = &s;
        }
      }
      (*disparity)(y, x) = static_cast<float>(nearest->z());
    }
  }
}

int DropHandPixels(const Eigen::Matrix4d& Q, const Eigen::Matrix3d& rectified_from_camera,
                   const cv::Point& origin, const Rigid3& camera_from_hand,
                   const std::vector<dataset::HandShape>& hand, cv::Mat1f* disparity) {
  constexpr double kGrowM = 0.005, kOnHandM = 0.01;
  cv::Mat1f& map = *disparity;
  const cv::Rect window(0, 0, map.cols, map.rows);
  const double f = Q(2, 3), cx = -Q(0, 3), cy = -Q(1, 3);
  // The pixels to test: the union of the shapes' projected bounds, in window coordinates.
  cv::Rect area;
  for (const dataset::HandShape& shape : hand) {
    cv::Rect bounds = window;
    if (shape.kind == dataset::HandShape::Kind::kBox) {
      double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
      bool in_front = true;
      for (int c = 0; c < 8 && in_front; ++c) {
        // The box grown by the margin, as the ray test grows it.
        const Eigen::Vector3d lo = shape.a_m.array() - kGrowM, hi = shape.b_m.array() + kGrowM;
        const Eigen::Vector3d corner((c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(),
                                     (c & 4) ? hi.z() : lo.z());
        const Eigen::Vector3d q = rectified_from_camera * (camera_from_hand * corner);
        in_front = q.z() > 0.01;
        const double u = f * q.x() / q.z() + cx, v = f * q.y() / q.z() + cy;
        x0 = std::min(x0, u);
        y0 = std::min(y0, v);
        x1 = std::max(x1, u);
        y1 = std::max(y1, v);
      }
      if (in_front) {
        // Grown by 2 px for rounding.
        bounds = cv::Rect(static_cast<int>(std::floor(x0)) - origin.x - 2,
                          static_cast<int>(std::floor(y0)) - origin.y - 2,
                          static_cast<int>(std::ceil(x1 - x0)) + 5,
                          static_cast<int>(std::ceil(y1 - y0)) + 5) &
                 window;
      }
    }
    area = area.area() == 0 ? bounds : (area | bounds);
  }
  const Eigen::Matrix3d camera_from_rectified = rectified_from_camera.transpose();
  int dropped = 0;
  for (int y = area.y; y < area.y + area.height; ++y) {
    for (int x = area.x; x < area.x + area.width; ++x) {
      float& d = map(y, x);
      if (!std::isfinite(d)) continue;
      const Eigen::Vector4d h = Q * Eigen::Vector4d(x + origin.x, y + origin.y, d, 1.0);
      if (!(h.w() > 0)) continue;
      const Eigen::Vector3d p = h.head<3>() / h.w();
      if (!(p.z() > 0)) continue;
      const double enter =
          dataset::RayToHandShapes(camera_from_hand, camera_from_rectified * p, hand, kGrowM);
      if (p.norm() >= enter - kOnHandM) {
        d = std::numeric_limits<float>::quiet_NaN();
        ++dropped;
      }
    }
  }
  return dropped;
}

bool BitEndsAtHand(const Rigid3& camera_from_hand, const std::vector<dataset::HandShape>& hand,
                   const Eigen::Vector3d& beyond_ray, double second_distance_m,
                   const Eigen::Vector3d& tip_in_camera, double row_angle_deg) {
  constexpr double kGrowM = 0.005, kBehindM = 0.02, kMinRowAngleDeg = 20.0;
  if (hand.empty() || !(row_angle_deg >= kMinRowAngleDeg)) return false;
  const double beyond = dataset::RayToHandShapes(camera_from_hand, beyond_ray, hand, kGrowM);
  if (!(beyond <= second_distance_m + kBehindM)) return false;
  const double tip = dataset::RayToHandShapes(camera_from_hand, tip_in_camera, hand, kGrowM);
  return !(tip <= tip_in_camera.norm() + kBehindM);
}

}  // namespace toolframe::stereo_tip
