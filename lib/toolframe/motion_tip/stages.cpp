#include "toolframe/motion_tip/stages.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <optional>

namespace toolframe::motion_tip {
namespace {

constexpr double kPi = 3.14159265358979323846;

// SSD of the (2r+1)^2 blocks at (xa, ya) in a and (xb, yb) in b, abandoned (returning a value
// above `cut`) once the partial sum exceeds `cut`. Preconditions: both blocks inside the images.
int BlockSsd(const cv::Mat1b& a, int xa, int ya, const cv::Mat1b& b, int xb, int yb, int r,
             int cut) {
  int sum = 0;
  for (int dy = -r; dy <= r; ++dy) {
    const uchar* pa = a.ptr<uchar>(ya + dy) + xa - r;
    const uchar* pb = b.ptr<uchar>(yb + dy) + xb - r;
    for (int i = 0; i < 2 * r + 1; ++i) {
      const int d = int(pa[i]) - int(pb[i]);
      sum += d * d;
    }
    if (sum > cut) return sum;
  }
  return sum;
}

Eigen::Vector2d UnitGradient(const EdgeImage& e, int x, int y) {
  const Eigen::Vector2d g(e.dx(y, x), e.dy(y, x));
  const double n = g.norm();
  return n > 0 ? Eigen::Vector2d(g / n) : Eigen::Vector2d::Zero();
}

}  // namespace

EdgeImage PrepareEdges(const cv::Mat1b& grey, const EdgeOptions& options, const cv::Mat3b* colour) {
  EdgeImage e;
  if (options.blur_sigma_px > 0) {
    cv::GaussianBlur(grey, e.smoothed, cv::Size(0, 0), options.blur_sigma_px);
  } else {
    e.smoothed = grey.clone();
  }
  if (options.colour && colour && colour->size() == grey.size()) {
    cv::Mat3b c;
    if (options.blur_sigma_px > 0) {
      cv::GaussianBlur(*colour, c, cv::Size(0, 0), options.blur_sigma_px);
    } else {
      c = *colour;
    }
    cv::Mat dxc, dyc;
    cv::Sobel(c, dxc, CV_16S, 1, 0, 3);
    cv::Sobel(c, dyc, CV_16S, 0, 1, 3);
    e.dx.create(grey.size());
    e.dy.create(grey.size());
    for (int y = 0; y < grey.rows; ++y) {
      const cv::Vec3s* gx = dxc.ptr<cv::Vec3s>(y);
      const cv::Vec3s* gy = dyc.ptr<cv::Vec3s>(y);
      short* ox = e.dx.ptr<short>(y);
      short* oy = e.dy.ptr<short>(y);
      for (int x = 0; x < grey.cols; ++x) {
        int best = 0, top = -1;
        for (int k = 0; k < 3; ++k) {
          const int m = gx[x][k] * gx[x][k] + gy[x][k] * gy[x][k];
          if (m > top) {
            top = m;
            best = k;
          }
        }
        ox[x] = gx[x][best];
        oy[x] = gy[x][best];
      }
    }
  } else {
    cv::Sobel(e.smoothed, e.dx, CV_16S, 1, 0, 3);
    cv::Sobel(e.smoothed, e.dy, CV_16S, 0, 1, 3);
  }
  cv::Canny(e.dx, e.dy, e.edges, options.canny_low, options.canny_high, true);
  return e;
}

std::vector<EdgeMotion> MatchEdges(const EdgeImage& a, const EdgeImage& b,
                                   const MotionOptions& options, int max_edges,
                                   const cv::Mat1b* other_smoothed) {
  const int w = a.edges.cols, h = a.edges.rows;
  const int r = options.patch_radius_px, big_r = options.search_radius_px;
  std::vector<EdgeMotion> out;
  if (b.edges.size() != a.edges.size() || w <= 2 * r || h <= 2 * r) return out;
  // The second frame's edge pixels in cells of 16 px (compressed rows), with their unit gradients.
  constexpr int kCell = 16;
  const int gw = (w + kCell - 1) / kCell, gh = (h + kCell - 1) / kCell;
  struct Edge {
    std::int16_t x, y;
    float nx, ny;
  };
  // Indexed by cell and orientation: 8 bins of 45 degrees of the signed gradient direction, so a
  // query reads only the bins its tolerance reaches.
  constexpr int kBins = 8;
  auto orientation_bin = [](double nx, double ny) {
    const int k = static_cast<int>(std::floor((std::atan2(ny, nx) + kPi) / (2 * kPi) * kBins));
    return ((k % kBins) + kBins) % kBins;
  };
  std::vector<int> start(static_cast<std::size_t>(gw * gh * kBins + 1), 0);
  std::vector<Edge> unsorted;
  std::vector<int> slot;
  for (int y = r; y < h - r; ++y) {
    for (int x = r; x < w - r; ++x) {
      if (!b.edges(y, x)) continue;
      const Eigen::Vector2d n = UnitGradient(b, x, y);
      const int k = ((y / kCell) * gw + x / kCell) * kBins + orientation_bin(n.x(), n.y());
      unsorted.push_back({static_cast<std::int16_t>(x), static_cast<std::int16_t>(y),
                          static_cast<float>(n.x()), static_cast<float>(n.y())});
      slot.push_back(k);
      ++start[static_cast<std::size_t>(k + 1)];
    }
  }
  for (std::size_t i = 1; i < start.size(); ++i) start[i] += start[i - 1];
  std::vector<Edge> cells(unsorted.size());
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < unsorted.size(); ++i)
      cells[static_cast<std::size_t>(fill[static_cast<std::size_t>(slot[i])]++)] = unsorted[i];
  }
  const int reach = static_cast<int>(std::ceil(options.orientation_tolerance_deg / 45.0));
  // The first frame's edge pixels, evenly thinned.
  std::vector<cv::Point> points;
  for (int y = r; y < h - r; ++y)
    for (int x = r; x < w - r; ++x)
      if (a.edges(y, x)) points.emplace_back(x, y);
  // Static edges (the zero displacement's block SSD within what noise gives, x 1.5) need no
  // search: they keep only the near-zero candidates, thinned to max_edges / 2 for the global
  // model; the others are thinned to max_edges and searched. Without the gate, all are thinned
  // together to max_edges.
  const int expected_static = static_cast<int>(1.5 * (2 * r + 1) * (2 * r + 1) * 2.0 *
                                               options.noise_grey * options.noise_grey);
  std::vector<cv::Point> moving, still;
  if (options.static_gate) {
    for (const cv::Point& p : points) {
      const bool is_still =
          BlockSsd(a.smoothed, p.x, p.y, b.smoothed, p.x, p.y, r, expected_static) <=
              expected_static ||
          (other_smoothed && BlockSsd(a.smoothed, p.x, p.y, *other_smoothed, p.x, p.y, r,
                                      expected_static) <= expected_static);
      (is_still ? still : moving).push_back(p);
    }
  } else {
    moving = points;
  }
  auto thin = [](const std::vector<cv::Point>& v, int most) {
    const std::size_t stride =
        most > 0 ? std::max<std::size_t>(1, (v.size() + static_cast<std::size_t>(most) - 1) /
                                                static_cast<std::size_t>(most))
                 : 1;
    std::vector<cv::Point> t;
    for (std::size_t k = 0; k < v.size(); k += stride) t.push_back(v[k]);
    return t;
  };
  std::vector<std::pair<cv::Point, bool>> work;  // (pixel, searched)
  for (const cv::Point& p : thin(moving, max_edges)) work.emplace_back(p, true);
  for (const cv::Point& p : thin(still, std::max(1, max_edges / 2))) work.emplace_back(p, false);
  const float cos_tol =
      static_cast<float>(std::cos(options.orientation_tolerance_deg * kPi / 180.0));
  // exp(-(SSD - best) / (4 noise^2)): a pixel difference of two noisy images has variance
  // 2 noise^2. Candidates beyond 12 units of that above the best carry no weight (e^-12).
  const double scale = 4.0 * options.noise_grey * options.noise_grey;
  const int slack = static_cast<int>(std::ceil(12.0 * scale));
  struct Match {
    int dx, dy, ssd;
  };
  std::vector<Match> matches;
  out.reserve(work.size());
  for (const auto& [point, search] : work) {
    const int x = point.x, y = point.y;
    const Eigen::Vector2d na = UnitGradient(a, x, y);
    if (na.squaredNorm() == 0) continue;
    matches.clear();
    int best = std::numeric_limits<int>::max();
    const int cx0 = std::max(0, (x - big_r) / kCell), cx1 = std::min(gw - 1, (x + big_r) / kCell);
    const int cy0 = std::max(0, (y - big_r) / kCell), cy1 = std::min(gh - 1, (y + big_r) / kCell);
    // Near-zero displacements where the second frame still has a gradient like this edge's (at
    // least half as strong, the same orientation) even if Canny did not mark it: a faint texture
    // edge that flickers. Where an object moved away, only the background's gradient is left, so
    // its edge is not pinned to the background. (Those already tried are tried again: harmless.)
    const double ga = std::hypot(double(a.dx(y, x)), double(a.dy(y, x)));
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (x + dx < r || y + dy < r || x + dx >= w - r || y + dy >= h - r) continue;
        const Eigen::Vector2d gb(b.dx(y + dy, x + dx), b.dy(y + dy, x + dx));
        if (gb.norm() < 0.5 * ga || gb.normalized().dot(na) < cos_tol) continue;
        const int cut = best == std::numeric_limits<int>::max() ? best : best + slack;
        const int ssd = BlockSsd(a.smoothed, x, y, b.smoothed, x + dx, y + dy, r, cut);
        if (ssd > cut) continue;
        matches.push_back({dx, dy, ssd});
        best = std::min(best, ssd);
      }
    }
    if (search) {  // a static edge keeps the near-zero candidates only
      // The orientation bins within the tolerance, each once.
      const int own = orientation_bin(na.x(), na.y());
      int bins[kBins];
      int n_bins = 0;
      if (2 * reach + 1 >= kBins) {
        for (int q = 0; q < kBins; ++q) bins[n_bins++] = q;
      } else {
        for (int q = -reach; q <= reach; ++q) bins[n_bins++] = ((own + q) % kBins + kBins) % kBins;
      }
      for (int cy = cy0; cy <= cy1; ++cy) {
        for (int cx = cx0; cx <= cx1; ++cx) {
          for (int q = 0; q < n_bins; ++q) {
            const int c = (cy * gw + cx) * kBins + bins[q];
            for (int i = start[static_cast<std::size_t>(c)];
                 i < start[static_cast<std::size_t>(c + 1)]; ++i) {
              const Edge& e = cells[static_cast<std::size_t>(i)];
              const int dx = e.x - x, dy = e.y - y;
              if (std::abs(dx) > big_r || std::abs(dy) > big_r) continue;
              if (e.nx * static_cast<float>(na.x()) + e.ny * static_cast<float>(na.y()) < cos_tol)
                continue;
              const int cut = best == std::numeric_limits<int>::max() ? best : best + slack;
              // The centre pixel's squared difference bounds the SSD from below.
              const int d0 = int(a.smoothed(y, x)) - int(b.smoothed(e.y, e.x));
              if (d0 * d0 > cut) continue;
              const int ssd = BlockSsd(a.smoothed, x, y, b.smoothed, e.x, e.y, r, cut);
              if (ssd > cut) continue;
              matches.push_back({dx, dy, ssd});
              best = std::min(best, ssd);
            }
          }
        }
      }
    }
    if (matches.empty()) continue;
    const Match* best_match = &matches[0];
    for (const Match& m : matches)
      if (m.ssd < best_match->ssd) best_match = &m;
    const Eigen::Vector2d d0(best_match->dx, best_match->dy);
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    double total = 0;
    for (const Match& m : matches) {
      if (m.ssd > best_match->ssd + slack) continue;  // weight below e^-12
      const double wgt = std::exp(-(m.ssd - best_match->ssd) / scale);
      const Eigen::Vector2d e = Eigen::Vector2d(m.dx, m.dy) - d0;
      cov += wgt * e * e.transpose();
      total += wgt;
    }
    EdgeMotion em;
    em.px = Eigen::Vector2d(x, y);
    em.normal = na;
    em.motion_px = d0;
    // A poor best match (its SSD above what two noisy views of one block give, (2r+1)^2 x
    // 2 noise^2) is an unreliable one: its covariance grows by that ratio.
    const double expected =
        (2 * r + 1) * (2 * r + 1) * 2.0 * options.noise_grey * options.noise_grey;
    const double inflation =
        options.inflate_poor_matches ? std::max(1.0, best_match->ssd / expected) : 1.0;
    em.covariance = inflation * (cov / total + Eigen::Matrix2d::Identity() / 12.0);
    em.ssd = best_match->ssd;
    out.push_back(em);
  }
  return out;
}

std::vector<EdgeMotion> TrackEdges(const EdgeImage& a, const EdgeImage& b,
                                   const MotionOptions& options, int max_edges) {
  std::vector<EdgeMotion> out;
  const int w = a.edges.cols, h = a.edges.rows, half = options.lk_window_px / 2;
  std::vector<cv::Point2f> points;
  for (int y = half; y < h - half; ++y)
    for (int x = half; x < w - half; ++x)
      if (a.edges(y, x)) points.emplace_back(static_cast<float>(x), static_cast<float>(y));
  if (points.empty() || b.smoothed.size() != a.smoothed.size()) return out;
  const std::size_t stride =
      max_edges > 0
          ? std::max<std::size_t>(1, (points.size() + static_cast<std::size_t>(max_edges) - 1) /
                                         static_cast<std::size_t>(max_edges))
          : 1;
  std::vector<cv::Point2f> thinned;
  for (std::size_t k = 0; k < points.size(); k += stride) thinned.push_back(points[k]);
  std::vector<cv::Point2f> moved;
  std::vector<uchar> status;
  std::vector<float> error;
  cv::calcOpticalFlowPyrLK(
      a.smoothed, b.smoothed, thinned, moved, status, error, cv::Size(2 * half + 1, 2 * half + 1),
      options.lk_levels,
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.03));
  // Structure tensor sums over the window (Sobel 3x3 is 8x the derivative).
  cv::Mat1f ix, iy, ixx, ixy, iyy;
  a.dx.convertTo(ix, CV_32F, 1.0 / 8.0);
  a.dy.convertTo(iy, CV_32F, 1.0 / 8.0);
  const cv::Size win(2 * half + 1, 2 * half + 1);
  cv::boxFilter(ix.mul(ix), ixx, CV_32F, win, {-1, -1}, false);
  cv::boxFilter(ix.mul(iy), ixy, CV_32F, win, {-1, -1}, false);
  cv::boxFilter(iy.mul(iy), iyy, CV_32F, win, {-1, -1}, false);
  const double noise2 = 2.0 * options.noise_grey * options.noise_grey;
  for (std::size_t i = 0; i < thinned.size(); ++i) {
    if (!status[i]) continue;
    const int x = static_cast<int>(thinned[i].x), y = static_cast<int>(thinned[i].y);
    Eigen::Matrix2d g;
    g << ixx(y, x), ixy(y, x), ixy(y, x), iyy(y, x);
    if (!(g.determinant() > 1e-9)) continue;
    EdgeMotion em;
    em.px = Eigen::Vector2d(x, y);
    em.normal = UnitGradient(a, x, y);
    if (em.normal.squaredNorm() == 0) continue;
    em.motion_px = Eigen::Vector2d(moved[i].x - thinned[i].x, moved[i].y - thinned[i].y);
    if (em.motion_px.norm() > options.search_radius_px) continue;
    em.covariance = noise2 * g.inverse() + Eigen::Matrix2d::Identity() / 12.0;
    em.ssd = 0;
    out.push_back(em);
  }
  return out;
}

GlobalMotion FitGlobalMotion(const std::vector<EdgeMotion>& edges, const MotionOptions& options) {
  GlobalMotion best;
  if (edges.size() < 6) return best;
  // Centred, scaled coordinates for conditioning: s = (p - c) / k.
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const EdgeMotion& e : edges) c += e.px;
  c /= static_cast<double>(edges.size());
  double k = 0;
  for (const EdgeMotion& e : edges) k += (e.px - c).norm();
  k = std::max(1.0, k / static_cast<double>(edges.size()));
  std::vector<Eigen::Matrix2d> info(edges.size());
  for (std::size_t i = 0; i < edges.size(); ++i) info[i] = edges[i].covariance.inverse();
  auto residual = [&](const Eigen::Matrix<double, 2, 3>& a, std::size_t i) {
    const Eigen::Vector3d s((edges[i].px.x() - c.x()) / k, (edges[i].px.y() - c.y()) / k, 1.0);
    const Eigen::Vector2d e = edges[i].motion_px - a * s;
    return std::sqrt(std::max(0.0, e.dot(info[i] * e)));
  };
  auto solve = [&](const std::vector<double>& weights, Eigen::Matrix<double, 2, 3>* a) {
    Eigen::Matrix<double, 6, 6> n = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> rhs = Eigen::Matrix<double, 6, 1>::Zero();
    for (std::size_t i = 0; i < edges.size(); ++i) {
      if (weights[i] <= 0) continue;
      const Eigen::Vector3d s((edges[i].px.x() - c.x()) / k, (edges[i].px.y() - c.y()) / k, 1.0);
      Eigen::Matrix<double, 2, 6> j = Eigen::Matrix<double, 2, 6>::Zero();
      j.block<1, 3>(0, 0) = s.transpose();
      j.block<1, 3>(1, 3) = s.transpose();
      n += weights[i] * j.transpose() * info[i] * j;
      rhs += weights[i] * j.transpose() * info[i] * edges[i].motion_px;
    }
    Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(n +
                                                  1e-9 * Eigen::Matrix<double, 6, 6>::Identity());
    if (ldlt.info() != Eigen::Success) return false;
    const Eigen::Matrix<double, 6, 1> x = ldlt.solve(rhs);
    if (!x.allFinite()) return false;
    a->row(0) = x.head<3>().transpose();
    a->row(1) = x.tail<3>().transpose();
    return true;
  };
  const double tc = options.tukey_c;
  auto refine = [&](Eigen::Matrix<double, 2, 3> a) {
    std::vector<double> weights(edges.size());
    for (int it = 0; it < options.affine_iterations; ++it) {
      for (std::size_t i = 0; i < edges.size(); ++i) {
        const double u = residual(a, i) / tc;
        weights[i] = u < 1 ? (1 - u * u) * (1 - u * u) : 0.0;
      }
      if (!solve(weights, &a)) break;
    }
    int inliers = 0;
    for (std::size_t i = 0; i < edges.size(); ++i) inliers += residual(a, i) < tc;
    return std::make_pair(a, inliers);
  };
  Eigen::Matrix<double, 2, 3> plain = Eigen::Matrix<double, 2, 3>::Zero();
  std::vector<Eigen::Matrix<double, 2, 3>> starts = {Eigen::Matrix<double, 2, 3>::Zero()};
  if (solve(std::vector<double>(edges.size(), 1.0), &plain)) starts.push_back(plain);
  Eigen::Matrix<double, 2, 3> chosen = Eigen::Matrix<double, 2, 3>::Zero();
  int most = -1;
  for (const auto& s : starts) {
    const auto [a, inliers] = refine(s);
    if (inliers > most) {
      most = inliers;
      chosen = a;
    }
    // "No motion" explaining most edges (a still camera) needs no second start.
    if (2 * most > static_cast<int>(edges.size())) break;
  }
  // Back to pixel coordinates: s = T (u, v, 1).
  Eigen::Matrix3d t;
  t << 1 / k, 0, -c.x() / k, 0, 1 / k, -c.y() / k, 0, 0, 1;
  best.affine = chosen * t;
  best.inliers = most;
  return best;
}

int RecheckAgainstModel(const EdgeImage& a, const EdgeImage& b, const GlobalMotion& global,
                        const MotionOptions& options, std::vector<EdgeMotion>* edges) {
  const int w = a.smoothed.cols, h = a.smoothed.rows, r = options.patch_radius_px;
  const double scale = 4.0 * options.noise_grey * options.noise_grey;
  int changed = 0;
  for (EdgeMotion& e : *edges) {
    const Eigen::Vector2d model = global.affine * Eigen::Vector3d(e.px.x(), e.px.y(), 1);
    const Eigen::Vector2d off = e.motion_px - model;
    if (off.dot(e.covariance.ldlt().solve(off)) < 9.0) continue;  // already explained
    const int x = static_cast<int>(e.px.x()), y = static_cast<int>(e.px.y());
    const int mx = static_cast<int>(std::lround(model.x())),
              my = static_cast<int>(std::lround(model.y()));
    const int cut = e.ssd + static_cast<int>(std::ceil(2.0 * scale));
    int best = std::numeric_limits<int>::max();
    Eigen::Vector2d at = Eigen::Vector2d::Zero();
    for (int dy = my - 1; dy <= my + 1; ++dy) {
      for (int dx = mx - 1; dx <= mx + 1; ++dx) {
        if (x + dx < r || y + dy < r || x + dx >= w - r || y + dy >= h - r) continue;
        const int ssd = BlockSsd(a.smoothed, x, y, b.smoothed, x + dx, y + dy, r, cut);
        if (ssd <= cut && ssd < best) {
          best = ssd;
          at = Eigen::Vector2d(dx, dy);
        }
      }
    }
    if (best <= cut) {
      e.motion_px = at;
      ++changed;
    }
  }
  return changed;
}

std::vector<double> MotionWeights(const std::vector<EdgeMotion>& edges, const GlobalMotion& global,
                                  const MotionOptions& options) {
  std::vector<double> w(edges.size());
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const Eigen::Vector2d e =
        edges[i].motion_px - global.affine * Eigen::Vector3d(edges[i].px.x(), edges[i].px.y(), 1);
    const double d2 = e.dot(edges[i].covariance.ldlt().solve(e));
    w[i] = std::min(options.max_weight, std::sqrt(std::max(0.0, d2)));
    const_cast<EdgeMotion&>(edges[i]).residual_speed_px = e.norm();
  }
  return w;
}

namespace {

// cv::GaussianBlur(grid, 5 x 5, sigma 1, BORDER_CONSTANT) evaluated at one pixel.
double BlurredAt(const cv::Mat1f& grid, int x, int y) {
  static const cv::Mat kernel = cv::getGaussianKernel(5, 1.0, CV_64F);
  double sum = 0.0;
  for (int j = -2; j <= 2; ++j) {
    const int yy = y + j;
    if (yy < 0 || yy >= grid.rows) continue;
    const float* row = grid.ptr<float>(yy);
    double line = 0.0;
    for (int i = -2; i <= 2; ++i) {
      const int xx = x + i;
      if (xx >= 0 && xx < grid.cols) line += kernel.at<double>(i + 2) * row[xx];
    }
    sum += kernel.at<double>(j + 2) * line;
  }
  return sum;
}

}  // namespace

std::vector<Candidate> InterestPoints(const std::vector<EdgeMotion>& edges,
                                      const std::vector<double>& weights, const cv::Size& size,
                                      const InterestOptions& options, int max_candidates,
                                      const std::function<bool(const Candidate&)>& admit,
                                      std::vector<Candidate>* peaks) {
  const int n_scales = options.scales;
  // The vote grids live in a per-thread workspace reused from call to call: allocating ~10 MB of
  // fresh grids per frame cost more in page faults than the voting itself (5x the voting's time
  // on a virtual machine with expensive faults; docs/motion-tip.md).
  struct Workspace {
    std::vector<cv::Mat1f> g, gc, gs, ux, uy, raw;
  };
  thread_local Workspace ws;
  for (std::vector<cv::Mat1f>* v : {&ws.g, &ws.gc, &ws.gs, &ws.ux, &ws.uy, &ws.raw})
    if (v->size() < static_cast<std::size_t>(n_scales))
      v->resize(static_cast<std::size_t>(n_scales));
  std::vector<cv::Mat1f> grids(static_cast<std::size_t>(n_scales));
  std::vector<cv::Mat1f> apex_x(grids.size()), apex_y(grids.size()), raw(grids.size());
  std::vector<double> radius(static_cast<std::size_t>(n_scales)),
      bin(static_cast<std::size_t>(n_scales));
  for (int s = 0; s < n_scales; ++s) {
    const double r = options.min_radius_px * std::pow(std::sqrt(2.0), s);
    const double b = std::max(1.0, r / options.bins_per_radius);
    radius[static_cast<std::size_t>(s)] = r;
    bin[static_cast<std::size_t>(s)] = b;
    const std::size_t si = static_cast<std::size_t>(s);
    const int rows = static_cast<int>(std::ceil(size.height / b)) + 1,
              cols = static_cast<int>(std::ceil(size.width / b)) + 1;
    auto zeroed = [&](cv::Mat1f& m) -> cv::Mat1f& {
      m.create(rows, cols);
      m.setTo(0.0f);
      return m;
    };
    cv::Mat1f& g = zeroed(ws.g[si]);
    // The voters' normals as doubled angles (v cos 2t, v sin 2t): two opposite normals (the two
    // sides of a bar) add up, the normals around an end's arc cancel.
    cv::Mat1f& gc = zeroed(ws.gc[si]);
    cv::Mat1f& gs = zeroed(ws.gs[si]);
    // And as unit vectors from the centre to the voter: their resultant points at the end's apex.
    cv::Mat1f& ux = zeroed(ws.ux[si]);
    cv::Mat1f& uy = zeroed(ws.uy[si]);
    auto splat = [&](cv::Mat1f& grid, double gx, double gy, double v) {
      const int x0 = static_cast<int>(std::floor(gx)), y0 = static_cast<int>(std::floor(gy));
      const double fx = gx - x0, fy = gy - y0;
      const double wt[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
      const int xs[4] = {x0, x0 + 1, x0, x0 + 1}, ys[4] = {y0, y0, y0 + 1, y0 + 1};
      for (int q = 0; q < 4; ++q)
        if (xs[q] >= 0 && ys[q] >= 0 && xs[q] < grid.cols && ys[q] < grid.rows)
          grid(ys[q], xs[q]) += static_cast<float>(v * wt[q]);
    };
    for (std::size_t i = 0; i < edges.size(); ++i) {
      // Edges that move with the global model (within 2 sigma) do not vote.
      if (weights[i] <= 2.0) continue;
      double v = std::pow(weights[i] - 2.0, options.weight_power);
      if (options.speed_votes) {
        // The edge's speed relative to the global model instead (the tip is the fastest end).
        if (weights[i] <= 3.0) continue;
        v = std::pow(edges[i].residual_speed_px, options.weight_power);
      }
      const double c2 =
          edges[i].normal.x() * edges[i].normal.x() - edges[i].normal.y() * edges[i].normal.y();
      const double s2 = 2 * edges[i].normal.x() * edges[i].normal.y();
      for (const double side : {1.0, -1.0}) {
        const Eigen::Vector2d c = edges[i].px + side * r * edges[i].normal;
        splat(g, c.x() / b - 0.5, c.y() / b - 0.5, v);
        splat(ux, c.x() / b - 0.5, c.y() / b - 0.5, -side * v * edges[i].normal.x());
        splat(uy, c.x() / b - 0.5, c.y() / b - 0.5, -side * v * edges[i].normal.y());
        if (options.end_power > 0) {
          splat(gc, c.x() / b - 0.5, c.y() / b - 0.5, v * c2);
          splat(gs, c.x() / b - 0.5, c.y() / b - 0.5, v * s2);
        }
      }
    }
    cv::GaussianBlur(g, g, cv::Size(5, 5), 1.0, 1.0, cv::BORDER_CONSTANT);
    // The apex grids are blurred only where they are read (at candidates): the same 5 x 5
    // Gaussian, summed at that bin.
    apex_x[static_cast<std::size_t>(s)] = ux;
    apex_y[static_cast<std::size_t>(s)] = uy;
    g.copyTo(ws.raw[si]);
    raw[si] = ws.raw[si];
    if (options.end_power > 0) {
      cv::GaussianBlur(gc, gc, cv::Size(5, 5), 1.0, 1.0, cv::BORDER_CONSTANT);
      cv::GaussianBlur(gs, gs, cv::Size(5, 5), 1.0, 1.0, cv::BORDER_CONSTANT);
      // Only where the response could reach the threshold (the factor is at most 1).
      const float floor_votes = static_cast<float>(options.min_response * r);
      for (int y = 0; y < g.rows; ++y) {
        float* gv = g.ptr<float>(y);
        const float* cv = gc.ptr<float>(y);
        const float* sv = gs.ptr<float>(y);
        for (int x = 0; x < g.cols; ++x) {
          if (!(gv[x] >= floor_votes)) {
            gv[x] = 0.0f;
            continue;
          }
          const double end = std::max(0.0, 1.0 - std::hypot(cv[x], sv[x]) / gv[x]);
          gv[x] *= static_cast<float>(options.end_power == 0.5 ? std::sqrt(end)
                                                               : std::pow(end, options.end_power));
        }
      }
    }
    g *= static_cast<float>(1.0 / r);
    grids[static_cast<std::size_t>(s)] = g;
  }
  auto sample = [&](int s, const Eigen::Vector2d& px) {
    const cv::Mat1f& g = grids[static_cast<std::size_t>(s)];
    const double b = bin[static_cast<std::size_t>(s)];
    const int x = static_cast<int>(std::floor(px.x() / b)),
              y = static_cast<int>(std::floor(px.y() / b));
    if (x < 0 || y < 0 || x >= g.cols || y >= g.rows) return 0.0f;
    return g(y, x);
  };
  std::vector<Candidate> found;
  for (int s = 0; s < n_scales; ++s) {
    const cv::Mat1f& g = grids[static_cast<std::size_t>(s)];
    const double b = bin[static_cast<std::size_t>(s)];
    for (int y = 1; y + 1 < g.rows; ++y) {
      for (int x = 1; x + 1 < g.cols; ++x) {
        const float v = g(y, x);
        if (v < options.min_response) continue;
        bool peak = true;
        for (int dy = -1; dy <= 1 && peak; ++dy)
          for (int dx = -1; dx <= 1 && peak; ++dx)
            if ((dx || dy) && (g(y + dy, x + dx) > v ||
                               (g(y + dy, x + dx) == v && (dy < 0 || (dy == 0 && dx < 0)))))
              peak = false;
        if (!peak) continue;
        // Sub-bin position: the centroid of the 3x3 neighbourhood.
        double sw = 0, sx = 0, sy = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const double q = g(y + dy, x + dx);
            sw += q;
            sx += q * dx;
            sy += q * dy;
          }
        const Eigen::Vector2d px((x + sx / sw + 0.5) * b, (y + sy / sw + 0.5) * b);
        if ((s > 0 && sample(s - 1, px) > v) || (s + 1 < n_scales && sample(s + 1, px) > v))
          continue;
        Candidate k;
        k.centre_px = px;
        k.px = px;
        k.scale_px = radius[static_cast<std::size_t>(s)];
        k.response = v;
        // The apex: from the centre by the radius toward the voters' resultant, when the votes
        // come from one side (an end); the centre itself for a closed shape.
        const Eigen::Vector2d u(BlurredAt(apex_x[static_cast<std::size_t>(s)], x, y),
                                BlurredAt(apex_y[static_cast<std::size_t>(s)], x, y));
        const double total = raw[static_cast<std::size_t>(s)](y, x);
        if (total > 0 && u.norm() > 0.3 * total) k.px = px + k.scale_px * u.normalized();
        found.push_back(k);
      }
    }
  }
  std::sort(found.begin(), found.end(),
            [](const Candidate& p, const Candidate& q) { return p.response > q.response; });
  if (peaks) *peaks = found;
  std::vector<Candidate> kept;
  for (const Candidate& c : found) {
    if (static_cast<int>(kept.size()) >= max_candidates) break;
    if (admit && !admit(c)) continue;
    bool near = false;
    for (const Candidate& k : kept)
      if ((k.px - c.px).norm() < std::max(k.scale_px, c.scale_px)) near = true;
    if (!near) kept.push_back(c);
  }
  return kept;
}

std::optional<Candidate> EndOfLargerScale(const std::vector<EdgeMotion>& edges,
                                          const std::vector<double>& weights,
                                          const std::vector<Candidate>& peaks,
                                          const Candidate& chosen, double min_ratio,
                                          double max_offset) {
  // A moving edge tangent to the circle at `at`: within max(1.5 px, r / 4) (the scales are a
  // factor sqrt(2) apart, so a side may lie up to r / 5 off the nearest scale's circle), its
  // normal within 30 degrees of `dir` (either sign).
  auto tangent = [&](const Eigen::Vector2d& at, const Eigen::Vector2d& dir, double r) {
    const double near = std::max(1.5, 0.25 * r);
    for (std::size_t i = 0; i < edges.size(); ++i)
      if (weights[i] > 2.0 && (edges[i].px - at).norm() <= near &&
          std::abs(edges[i].normal.dot(dir)) >= 0.866)
        return true;
    return false;
  };
  std::optional<Candidate> best;
  for (const Candidate& k : peaks) {
    if (k.scale_px <= chosen.scale_px * 1.01 || k.response < min_ratio * chosen.response) continue;
    const Eigen::Vector2d u = k.px - k.centre_px;
    if (u.norm() < 0.5 * k.scale_px) continue;  // a closed shape: no end
    const Eigen::Vector2d q = chosen.px - k.centre_px, a = u.normalized();
    const double along = q.dot(a), across = std::abs(q.x() * a.y() - q.y() * a.x());
    if (along < 0.4 * k.scale_px || along > 1.4 * k.scale_px || across < 0.25 * k.scale_px ||
        across > max_offset * k.scale_px)
      continue;
    // An end, not any circle through the corner: tangent to the tool's end at the apex and to
    // both its sides, level with the centre and a quarter radius behind it (the sides run on
    // into the tool's body; a circle across a hammer's whole head would touch its face and
    // peen, which do not run on behind).
    const Eigen::Vector2d side(-a.y(), a.x());
    const double r = k.scale_px;
    bool sides = tangent(k.px, a, r);
    for (const double behind : {0.0, -0.25 * r})
      for (const double sign : {1.0, -1.0})
        sides = sides && tangent(k.centre_px + sign * r * side + behind * a, side, r);
    if (!sides) continue;
    // The narrowest such end: the corner's own (a hammer's face, not its whole head).
    if (!best || k.scale_px < best->scale_px * 0.99 ||
        (k.scale_px < best->scale_px * 1.01 && k.response > best->response))
      best = k;
  }
  return best;
}

std::optional<Eigen::Vector2d> EndAlongAxis(const std::vector<EdgeMotion>& edges,
                                            const std::vector<double>& weights,
                                            const Candidate& candidate,
                                            const Eigen::Vector2d& hand_px, double max_extend_px,
                                            double min_anisotropy, const RidgeOptions& ridge) {
  const double r = candidate.scale_px;
  const Eigen::Vector2d p0 = candidate.px;
  // The axis: across the dominant direction of the nearby moving edges' normals. (The apex's own
  // direction, centre to apex, is no axis: on a thin cone the operator fires on one side, and
  // that direction points across the tool.)
  const double window = std::max(3 * r, 10.0);
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  int n = 0;
  for (std::size_t i = 0; i < edges.size(); ++i) {
    if (weights[i] <= 2.0 || (edges[i].px - p0).norm() > window) continue;
    scatter += edges[i].normal * edges[i].normal.transpose();
    ++n;
  }
  if (n < 6) return std::nullopt;
  const double trace = scatter.trace(), det = scatter.determinant();
  const double disc = std::sqrt(std::max(0.0, 0.25 * trace * trace - det));
  const double across_eig = 0.5 * trace + disc, along_eig = 0.5 * trace - disc;
  if (across_eig < min_anisotropy * std::max(along_eig, 1e-9)) return std::nullopt;
  // The principal direction of a symmetric 2x2 matrix in closed form, turned by 90 degrees.
  const double angle = 0.5 * std::atan2(2 * scatter(0, 1), scatter(0, 0) - scatter(1, 1));
  Eigen::Vector2d d(-std::sin(angle), std::cos(angle));
  if (d.dot(p0 - hand_px) < 0) d = -d;
  const Eigen::Vector2d across(-d.y(), d.x());
  const double half_width = std::max(r, 2.0);
  std::vector<double> along;
  for (std::size_t i = 0; i < edges.size(); ++i) {
    if (weights[i] <= 2.0) continue;
    const Eigen::Vector2d q = edges[i].px - p0;
    const double a = q.dot(d);
    if (a < -3.0 || a > max_extend_px || std::abs(q.dot(across)) > half_width) continue;
    along.push_back(a);
  }
  std::sort(along.begin(), along.end());
  constexpr double kMaxGapPx = 3.0;
  double reach = 0.0;
  for (const double a : along) {
    if (a <= reach) continue;
    if (a - reach > kMaxGapPx) break;
    reach = a;
  }
  if (reach <= 0.5) return std::nullopt;
  Eigen::Vector2d end = p0 + reach * d;
  // Beyond the last edge: on along the axis while the image still shows a thin ridge there that
  // has moved (the next frame differs at that pixel): the last pixels of a pale or dark point, too
  // faint for Canny, and not background structure in line with the axis, which holds still.
  if (ridge.image && ridge.next && ridge.max_px > 0) {
    const cv::Mat1b& img = *ridge.image;
    auto at = [&](const cv::Mat1b& m, const Eigen::Vector2d& q) {  // bilinear, NaN outside
      const int x0 = static_cast<int>(std::floor(q.x())), y0 = static_cast<int>(std::floor(q.y()));
      if (x0 < 0 || y0 < 0 || x0 + 1 >= m.cols || y0 + 1 >= m.rows)
        return std::numeric_limits<double>::quiet_NaN();
      const double fx = q.x() - x0, fy = q.y() - y0;
      return (1 - fy) * ((1 - fx) * m(y0, x0) + fx * m(y0, x0 + 1)) +
             fy * ((1 - fx) * m(y0 + 1, x0) + fx * m(y0 + 1, x0 + 1));
    };
    auto contrast = [&](const Eigen::Vector2d& q) {
      return at(img, q) - 0.5 * (at(img, q + 3.0 * across) + at(img, q - 3.0 * across));
    };
    double sign = 0.0, best = 0.0;
    for (double c = -2.0; c <= 2.0; c += 0.5) {
      const double v = contrast(end + c * across);
      if (std::isfinite(v) && std::abs(v) > best) {
        best = std::abs(v);
        sign = v > 0 ? 1.0 : -1.0;
      }
    }
    Eigen::Vector2d track = end;
    for (double s = 1.0; sign != 0.0 && s <= ridge.max_px; s += 1.0) {
      const Eigen::Vector2d q = track + d;
      double top = -std::numeric_limits<double>::infinity(), offset = 0.0;
      for (double c = -1.0; c <= 1.0; c += 0.5) {
        const double v = sign * contrast(q + c * across);
        if (std::isfinite(v) && v > top) {
          top = v;
          offset = c;
        }
      }
      const Eigen::Vector2d r_px = q + offset * across;
      const double moved = std::abs(at(img, r_px) - at(*ridge.next, r_px));
      if (!(top >= ridge.min_grey) || !(moved >= ridge.min_moved * top)) break;
      track = r_px;
    }
    end = track;
  }
  return end;
}

}  // namespace toolframe::motion_tip
