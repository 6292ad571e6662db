#include "toolframe/levelset/chan_vese.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace toolframe::levelset {
namespace {

cv::Mat1f ToFloat(const cv::Mat& grey) {
  cv::Mat1f out;
  if (grey.type() == CV_8UC1) {
    grey.convertTo(out, CV_32F);
  } else if (grey.type() == CV_32FC1) {
    out = grey.clone();
  } else {
    throw std::invalid_argument("ChanVese: the image must be CV_8UC1 or CV_32FC1");
  }
  return out;
}

// Mean of `image` over mask != 0 (0 when the mask is empty).
double MaskedMean(const cv::Mat1f& image, const cv::Mat1b& mask) {
  return cv::countNonZero(mask) > 0 ? cv::mean(image, mask)[0] : 0.0;
}

inline float At(const cv::Mat1f& m, int y, int x) {
  y = std::clamp(y, 0, m.rows - 1);
  x = std::clamp(x, 0, m.cols - 1);
  return m(y, x);
}

}  // namespace

cv::Mat1f SignedDistance(const cv::Mat1b& inside) {
  const cv::Mat1b in = inside != 0;
  const cv::Mat1b out = inside == 0;
  cv::Mat1f to_outside, to_inside;  // distance of each pixel to the nearest pixel of the other set
  cv::distanceTransform(in, to_outside, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  cv::distanceTransform(out, to_inside, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  cv::Mat1f phi(inside.size());
  for (int y = 0; y < phi.rows; ++y) {
    for (int x = 0; x < phi.cols; ++x) {
      // A pixel next to the boundary is 1 px from the other set's pixel centre; the boundary lies
      // half-way: +-0.5.
      phi(y, x) = in(y, x) ? -(to_outside(y, x) - 0.5f) : to_inside(y, x) - 0.5f;
    }
  }
  return phi;
}

double MaskIoU(const cv::Mat1b& a, const cv::Mat1b& b) {
  const cv::Mat1b ab = (a != 0) & (b != 0);
  const cv::Mat1b aob = (a != 0) | (b != 0);
  const int u = cv::countNonZero(aob);
  return u == 0 ? 1.0 : static_cast<double>(cv::countNonZero(ab)) / u;
}

double ChanVeseEnergy(const cv::Mat1f& grey, const cv::Mat1f& phi, const ChanVeseOptions& options) {
  cv::Mat1f h(phi.size());  // H(-phi): 1 inside
  for (int y = 0; y < phi.rows; ++y)
    for (int x = 0; x < phi.cols; ++x) h(y, x) = 1.0f / (1.0f + std::exp(phi(y, x)));
  const double sum_h = cv::sum(h)[0];
  const double sum_ih = cv::sum(grey.mul(h))[0];
  const double sum_i = cv::sum(grey)[0];
  const double area = static_cast<double>(phi.total());
  const double c_in = sum_h > 0 ? sum_ih / sum_h : 0.0;
  const double c_out = area - sum_h > 0 ? (sum_i - sum_ih) / (area - sum_h) : 0.0;
  double length = 0.0, inside = 0.0, outside = 0.0;
  for (int y = 0; y < phi.rows; ++y) {
    for (int x = 0; x < phi.cols; ++x) {
      const double hx = 0.5 * (At(h, y, x + 1) - At(h, y, x - 1));
      const double hy = 0.5 * (At(h, y + 1, x) - At(h, y - 1, x));
      length += std::sqrt(hx * hx + hy * hy);
      const double i = grey(y, x);
      inside += (i - c_in) * (i - c_in) * h(y, x);
      outside += (i - c_out) * (i - c_out) * (1.0 - h(y, x));
    }
  }
  return options.mu * length + options.lambda_inside * inside + options.lambda_outside * outside;
}

// Throws std::invalid_argument on bad input (the checks of ChanVese's contract).
static void Validate(const cv::Mat& grey, const cv::Mat& initial_inside,
                     const ChanVeseOptions& options) {
  if (grey.empty()) throw std::invalid_argument("ChanVese: empty image");
  if (initial_inside.type() != CV_8UC1 || initial_inside.size() != grey.size()) {
    throw std::invalid_argument("ChanVese: the initial mask must be CV_8UC1 of the image's size");
  }
  if (!(options.mu >= 0 && options.lambda_inside >= 0 && options.lambda_outside >= 0 &&
        options.step_px > 0 && options.max_iterations >= 0 && options.reinitialise_every >= 1 &&
        options.stable_iterations >= 1 &&
        options.narrow_band_px > options.step_px * options.reinitialise_every)) {
    throw std::invalid_argument(
        "ChanVese: need mu, lambdas >= 0, step > 0, reinitialise_every >= 1 and a narrow band "
        "wider than step_px * reinitialise_every");
  }
  const int initial = cv::countNonZero(initial_inside);
  if (initial == 0 || initial == static_cast<int>(initial_inside.total())) {
    throw std::invalid_argument(
        "ChanVese: the initial contour must enclose some but not all pixels");
  }
  if (!options.domain.empty() &&
      (options.domain.type() != CV_8UC1 || options.domain.size() != grey.size())) {
    throw std::invalid_argument("ChanVese: the domain must be CV_8UC1 of the image's size");
  }
  if (!options.keep_inside.empty() &&
      (options.keep_inside.type() != CV_8UC1 || options.keep_inside.size() != grey.size())) {
    throw std::invalid_argument("ChanVese: keep_inside must be CV_8UC1 of the image's size");
  }
}

ChanVeseResult ChanVeseReference(const cv::Mat& grey, const cv::Mat& initial_inside,
                                 const ChanVeseOptions& options) {
  Validate(grey, initial_inside, options);
  const cv::Mat1f image = ToFloat(grey);
  ChanVeseResult result;
  cv::Mat1f phi = SignedDistance(cv::Mat1b(initial_inside));
  const cv::Mat1b may_be_inside = initial_inside != 0;
  const cv::Mat1b core = options.keep_inside.empty() ? cv::Mat1b(grey.size(), uchar(0))
                                                     : cv::Mat1b(options.keep_inside != 0);
  const cv::Mat1b domain =
      options.domain.empty() ? cv::Mat1b(grey.size(), uchar(255)) : cv::Mat1b(options.domain != 0);
  cv::Mat1b inside = phi < 0;
  cv::Mat1f speed(phi.size(), 0.0f);
  const float band = static_cast<float>(options.narrow_band_px);
  cv::Mat1b snapshot = inside.clone();
  for (int it = 1; it <= options.max_iterations; ++it) {
    const double c_in = MaskedMean(image, inside & domain);
    const double c_out = MaskedMean(image, ~inside & domain);
    // Eq. A.5 with phi < 0 inside: d(phi)/dt = |grad phi| [l_i (I - c_i)^2 - l_o (I - c_o)^2
    // + mu * kappa], kappa = div(grad phi / |grad phi|) (central differences).
    float largest = 0.0f;
    for (int y = 0; y < phi.rows; ++y) {
      for (int x = 0; x < phi.cols; ++x) {
        float& s = speed(y, x);
        s = 0.0f;
        if (std::abs(phi(y, x)) >= band || !domain(y, x)) continue;
        const float c = phi(y, x);
        const float l = At(phi, y, x - 1), r = At(phi, y, x + 1);
        const float u = At(phi, y - 1, x), d = At(phi, y + 1, x);
        const float px = 0.5f * (r - l), py = 0.5f * (d - u);
        const float pxx = r - 2 * c + l, pyy = d - 2 * c + u;
        const float pxy = 0.25f * (At(phi, y + 1, x + 1) - At(phi, y + 1, x - 1) -
                                   At(phi, y - 1, x + 1) + At(phi, y - 1, x - 1));
        const float g2 = px * px + py * py;
        const float g = std::sqrt(g2) + 1e-6f;
        const float kappa = (pxx * py * py - 2 * px * py * pxy + pyy * px * px) / (g2 * g + 1e-6f);
        const double i = image(y, x);
        const double data = options.lambda_inside * (i - c_in) * (i - c_in) -
                            options.lambda_outside * (i - c_out) * (i - c_out);
        s = static_cast<float>(g * (data + options.mu * kappa));
        largest = std::max(largest, std::abs(s));
      }
    }
    result.iterations = it;
    if (largest <= 0.0f) {
      result.converged = true;
      break;
    }
    // The step: the 90th percentile of |speed| in the band moves step_px, and no pixel more than
    // that (the largest speeds are noise extremes; normalising by them would stall the rest).
    std::vector<float> magnitudes;
    magnitudes.reserve(4096);
    for (int y = 0; y < phi.rows; ++y)
      for (int x = 0; x < phi.cols; ++x)
        if (speed(y, x) != 0.0f) magnitudes.push_back(std::abs(speed(y, x)));
    const auto p90 = magnitudes.begin() + static_cast<std::ptrdiff_t>(magnitudes.size() * 9 / 10);
    std::nth_element(magnitudes.begin(), p90, magnitudes.end());
    const float step = static_cast<float>(options.step_px);
    const float dt = step / std::max(*p90, 1e-12f);
    for (int y = 0; y < phi.rows; ++y) {
      for (int x = 0; x < phi.cols; ++x) {
        float& v = phi(y, x);
        v += std::clamp(dt * speed(y, x), -step, step);
        if ((options.shrink_only && !may_be_inside(y, x)) || !domain(y, x)) v = std::max(v, 0.5f);
        if (core(y, x)) v = std::min(v, -0.5f);
      }
    }
    if (it % options.reinitialise_every == 0) {
      // Back to a signed distance away from the contour; the pixels next to it (|phi| < 1) keep
      // their values, which hold the contour's sub-pixel position (a distance transform of the
      // mask alone would reset them to +-0.5 and undo steps smaller than half a pixel).
      const cv::Mat1f distance = SignedDistance(phi < 0);
      for (int y = 0; y < phi.rows; ++y)
        for (int x = 0; x < phi.cols; ++x)
          if (std::abs(phi(y, x)) >= 1.0f || (phi(y, x) < 0) != (distance(y, x) < 0))
            phi(y, x) = distance(y, x);
    }
    inside = phi < 0;
    // At the optimum the contour's pixels flicker (the descent overshoots by up to a step), so
    // convergence compares masks `stable_iterations` apart: at most 2 % of the contour's length
    // (at least 1 px) may differ, which slow but steady motion would exceed.
    if (it % options.stable_iterations == 0) {
      const int changed = cv::countNonZero(inside != snapshot);
      const int allowed = std::max(1, cv::countNonZero(cv::abs(phi) < 1.0f) / 50);
      if (changed <= allowed) {
        result.converged = true;
        break;
      }
      snapshot = inside.clone();
    }
  }
  result.inside = inside;
  result.phi = phi;
  result.c_inside = MaskedMean(image, inside & domain);
  result.c_outside = MaskedMean(image, ~inside & domain);
  result.energy = ChanVeseEnergy(image, phi, options);
  return result;
}

namespace {

// Per-pixel flags of the sparse scheme.
constexpr std::uint8_t kFixedOutside = 1;     // shrink_only and outside the initial contour, or off
                                              // the domain: phi >= 0.5 whatever the descent says
constexpr std::uint8_t kFixedInside = 2;      // keep_inside: phi <= -0.5
constexpr std::uint8_t kInDomain = 4;         // in Omega: counts in the means, may move
constexpr std::uint8_t kImageBorder = 8;      // first or last row or column: clamped stencil
constexpr std::uint8_t kSnapshotInside = 16;  // inside at the last convergence snapshot

constexpr float kFar = std::numeric_limits<float>::infinity();

struct Offset {
  int linear;  // dy * cols + dx
  int dy, dx;
  float distance;
};

}  // namespace

ChanVeseResult ChanVese(const cv::Mat& grey, const cv::Mat& initial_inside,
                        const ChanVeseOptions& options) {
  Validate(grey, initial_inside, options);
  const cv::Mat1f image = ToFloat(grey);  // continuous (a new matrix)
  const int rows = image.rows, cols = image.cols;
  const int n = rows * cols;
  const float* img = image.ptr<float>(0);
  const float band_px = static_cast<float>(options.narrow_band_px);
  // Distances are exact up to `reach` px from the contour: the band (|phi| < band_px) and the
  // neighbours its stencil reads (at most sqrt(2) farther) lie within it. Beyond: +-(reach + 0.5).
  const int reach = static_cast<int>(std::ceil(options.narrow_band_px)) + 2;
  const float beyond = static_cast<float>(reach) + 0.5f;

  // Flags, the initial inside (the constraints applied: keep_inside wins over the domain) and the
  // running sums of the means (eqs. A.3-A.4 for the sharp partition, over the domain).
  std::vector<std::uint8_t> flags(static_cast<std::size_t>(n));
  cv::Mat1f phi(rows, cols);
  float* ph = phi.ptr<float>(0);
  double sum_in = 0.0, sum_out = 0.0;
  long n_in = 0, n_out = 0;
  for (int y = 0; y < rows; ++y) {
    const uchar* ini = initial_inside.ptr<uchar>(y);
    const uchar* dom = options.domain.empty() ? nullptr : options.domain.ptr<uchar>(y);
    const uchar* core = options.keep_inside.empty() ? nullptr : options.keep_inside.ptr<uchar>(y);
    const bool border_row = y == 0 || y == rows - 1;
    for (int x = 0; x < cols; ++x) {
      const int i = y * cols + x;
      const bool in_domain = dom == nullptr || dom[x] != 0;
      std::uint8_t f = in_domain ? kInDomain : 0;
      if (!in_domain || (options.shrink_only && ini[x] == 0)) f |= kFixedOutside;
      if (core != nullptr && core[x] != 0) f |= kFixedInside;
      if (border_row || x == 0 || x == cols - 1) f |= kImageBorder;
      const bool in = (f & kFixedInside) != 0 || (ini[x] != 0 && (f & kFixedOutside) == 0);
      if (in) f |= kSnapshotInside;
      flags[static_cast<std::size_t>(i)] = f;
      ph[i] = in ? -beyond : beyond;
      if (in_domain) {
        if (in) {
          sum_in += img[i];
          ++n_in;
        } else {
          sum_out += img[i];
          ++n_out;
        }
      }
    }
  }

  std::vector<Offset> offsets;
  for (int dy = -reach; dy <= reach; ++dy)
    for (int dx = -reach; dx <= reach; ++dx)
      if ((dx != 0 || dy != 0) && dx * dx + dy * dy <= reach * reach)
        offsets.push_back(
            {dy * cols + dx, dy, dx, std::sqrt(static_cast<float>(dx * dx + dy * dy))});

  // A contour pixel has a 4-neighbour on the other side. The nearest pixel of the other side to
  // any pixel is such a pixel (else one of its 4-neighbours would be nearer), so splatting the
  // offsets from the contour pixels gives the exact distance transform up to `reach`.
  auto is_contour = [&](int i) {
    const bool in = ph[i] < 0;
    if ((flags[static_cast<std::size_t>(i)] & kImageBorder) == 0) {
      return (ph[i - 1] < 0) != in || (ph[i + 1] < 0) != in || (ph[i - cols] < 0) != in ||
             (ph[i + cols] < 0) != in;
    }
    const int y = i / cols, x = i - y * cols;
    return (x > 0 && (ph[i - 1] < 0) != in) || (x < cols - 1 && (ph[i + 1] < 0) != in) ||
           (y > 0 && (ph[i - cols] < 0) != in) || (y < rows - 1 && (ph[i + cols] < 0) != in);
  };
  std::vector<float> distance(static_cast<std::size_t>(n), kFar);
  std::vector<int> region, next_region, contour, band, flipped;
  region.reserve(4096);
  next_region.reserve(4096);
  // Back to a signed distance within `reach` of the contour, as SignedDistance(phi < 0) would give
  // there; the pixels with |phi| < 1 keep their values (the contour's sub-pixel position), as in
  // ChanVeseReference. `region` holds the pixels within `reach` of the previous contour.
  auto reinitialise = [&](bool whole_image) {
    contour.clear();
    if (whole_image) {
      for (int i = 0; i < n; ++i)
        if (is_contour(i)) contour.push_back(i);
    } else {
      for (const int i : region)
        if (is_contour(i)) contour.push_back(i);
      for (const int i : region) distance[static_cast<std::size_t>(i)] = kFar;
    }
    next_region.clear();
    for (const int b : contour) {
      const bool in = ph[b] < 0;
      const int y = b / cols, x = b - y * cols;
      const bool clear = y >= reach && y < rows - reach && x >= reach && x < cols - reach;
      for (const Offset& o : offsets) {
        if (!clear) {
          const int ty = y + o.dy, tx = x + o.dx;
          if (ty < 0 || ty >= rows || tx < 0 || tx >= cols) continue;
        }
        const int t = b + o.linear;
        if ((ph[t] < 0) == in) continue;
        float& d = distance[static_cast<std::size_t>(t)];
        if (d == kFar) next_region.push_back(t);
        d = std::min(d, o.distance);
      }
    }
    for (const int i : region) {  // left the region: beyond `reach`
      if (distance[static_cast<std::size_t>(i)] == kFar && std::abs(ph[i]) >= 1.0f)
        ph[i] = ph[i] < 0 ? -beyond : beyond;
    }
    for (const int i : next_region) {
      if (std::abs(ph[i]) >= 1.0f) {
        const float d = distance[static_cast<std::size_t>(i)] - 0.5f;
        ph[i] = ph[i] < 0 ? -d : d;
      }
    }
    region.swap(next_region);
    band.clear();
    for (const int i : region)
      if (std::abs(ph[i]) < band_px && (flags[static_cast<std::size_t>(i)] & kInDomain) != 0)
        band.push_back(i);
  };
  reinitialise(true);

  ChanVeseResult result;
  std::vector<float> speed, magnitudes;
  int changed = 0;  // pixels whose side differs from the snapshot's
  const float step = static_cast<float>(options.step_px);
  for (int it = 1; it <= options.max_iterations; ++it) {
    const double c_in = n_in > 0 ? sum_in / static_cast<double>(n_in) : 0.0;
    const double c_out = n_out > 0 ? sum_out / static_cast<double>(n_out) : 0.0;
    // Eq. A.5 over the band, as in ChanVeseReference. The band only loses pixels between
    // reinitialisations (a pixel outside it does not move), so the list from the last one holds it.
    float largest = 0.0f;
    speed.resize(band.size());
    magnitudes.clear();
    for (std::size_t k = 0; k < band.size(); ++k) {
      const int i = band[k];
      const float c = ph[i];
      speed[k] = 0.0f;
      if (std::abs(c) >= band_px) continue;
      float l, r, u, d, ul, ur, dl, dr;
      if ((flags[static_cast<std::size_t>(i)] & kImageBorder) == 0) {
        l = ph[i - 1];
        r = ph[i + 1];
        u = ph[i - cols];
        d = ph[i + cols];
        ul = ph[i - cols - 1];
        ur = ph[i - cols + 1];
        dl = ph[i + cols - 1];
        dr = ph[i + cols + 1];
      } else {
        const int y = i / cols, x = i - y * cols;
        l = At(phi, y, x - 1);
        r = At(phi, y, x + 1);
        u = At(phi, y - 1, x);
        d = At(phi, y + 1, x);
        ul = At(phi, y - 1, x - 1);
        ur = At(phi, y - 1, x + 1);
        dl = At(phi, y + 1, x - 1);
        dr = At(phi, y + 1, x + 1);
      }
      const float px = 0.5f * (r - l), py = 0.5f * (d - u);
      const float pxx = r - 2 * c + l, pyy = d - 2 * c + u;
      const float pxy = 0.25f * (dr - dl - ur + ul);
      const float g2 = px * px + py * py;
      const float g = std::sqrt(g2) + 1e-6f;
      const float kappa = (pxx * py * py - 2 * px * py * pxy + pyy * px * px) / (g2 * g + 1e-6f);
      const double v = img[i];
      const double data = options.lambda_inside * (v - c_in) * (v - c_in) -
                          options.lambda_outside * (v - c_out) * (v - c_out);
      const float s = static_cast<float>(g * (data + options.mu * kappa));
      speed[k] = s;
      if (s != 0.0f) magnitudes.push_back(std::abs(s));
      largest = std::max(largest, std::abs(s));
    }
    result.iterations = it;
    if (largest <= 0.0f) {
      result.converged = true;
      break;
    }
    const auto p90 = magnitudes.begin() + static_cast<std::ptrdiff_t>(magnitudes.size() * 9 / 10);
    std::nth_element(magnitudes.begin(), p90, magnitudes.end());
    const float dt = step / std::max(*p90, 1e-12f);
    // The step; a pixel changing sides moves its grey level between the running sums.
    for (std::size_t k = 0; k < band.size(); ++k) {
      if (speed[k] == 0.0f) continue;
      const int i = band[k];
      const std::uint8_t f = flags[static_cast<std::size_t>(i)];
      float& v = ph[i];
      const bool was_in = v < 0;
      v += std::clamp(dt * speed[k], -step, step);
      if ((f & kFixedOutside) != 0) v = std::max(v, 0.5f);
      if ((f & kFixedInside) != 0) v = std::min(v, -0.5f);
      const bool in = v < 0;
      if (in == was_in) continue;
      const double g = img[i];
      if (in) {
        sum_in += g;
        sum_out -= g;
        ++n_in;
        --n_out;
      } else {
        sum_in -= g;
        sum_out += g;
        --n_in;
        ++n_out;
      }
      changed += in != ((f & kSnapshotInside) != 0) ? 1 : -1;
      flipped.push_back(i);
    }
    if (it % options.reinitialise_every == 0) reinitialise(false);
    // Convergence as in ChanVeseReference: the masks `stable_iterations` apart differ in at most
    // 2 % of the contour's length (|phi| < 1 only happens within `region`).
    if (it % options.stable_iterations == 0) {
      int near = 0;
      for (const int i : region) near += std::abs(ph[i]) < 1.0f ? 1 : 0;
      if (changed <= std::max(1, near / 50)) {
        result.converged = true;
        break;
      }
      for (const int i : flipped) {
        std::uint8_t& f = flags[static_cast<std::size_t>(i)];
        f = static_cast<std::uint8_t>(ph[i] < 0 ? (f | kSnapshotInside) : (f & ~kSnapshotInside));
      }
      flipped.clear();
      changed = 0;
    }
  }
  result.inside = phi < 0;
  result.c_inside = n_in > 0 ? sum_in / static_cast<double>(n_in) : 0.0;
  result.c_outside = n_out > 0 ? sum_out / static_cast<double>(n_out) : 0.0;
  if (options.full_outputs) {
    // The signed distance beyond `reach` (the reference keeps the one of its last
    // reinitialisation there; the contour has moved less than reinitialise_every steps since).
    cv::Mat1f full = SignedDistance(result.inside);
    float* fu = full.ptr<float>(0);
    for (const int i : region) fu[i] = ph[i];
    result.phi = full;
    result.energy = ChanVeseEnergy(image, full, options);
  } else {
    result.phi = phi;
    result.energy = std::numeric_limits<double>::quiet_NaN();
  }
  return result;
}

}  // namespace toolframe::levelset
