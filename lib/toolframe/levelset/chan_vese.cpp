#include "toolframe/levelset/chan_vese.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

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

ChanVeseResult ChanVese(const cv::Mat& grey, const cv::Mat& initial_inside,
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
  const cv::Mat1f image = ToFloat(grey);
  ChanVeseResult result;
  cv::Mat1f phi = SignedDistance(cv::Mat1b(initial_inside));
  const cv::Mat1b may_be_inside = initial_inside != 0;
  if (!options.domain.empty() &&
      (options.domain.type() != CV_8UC1 || options.domain.size() != grey.size())) {
    throw std::invalid_argument("ChanVese: the domain must be CV_8UC1 of the image's size");
  }
  if (!options.keep_inside.empty() &&
      (options.keep_inside.type() != CV_8UC1 || options.keep_inside.size() != grey.size())) {
    throw std::invalid_argument("ChanVese: keep_inside must be CV_8UC1 of the image's size");
  }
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

}  // namespace toolframe::levelset
