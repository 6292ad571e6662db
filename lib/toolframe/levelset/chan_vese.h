// The two-phase Chan-Vese level set of paper 1, Appendix A: a contour that minimises
//   E = mu * Length(G) + lambda_in * sum_inside |I - c_in|^2 + lambda_out * sum_outside |I -
//   c_out|^2
// (eqs. A.1-A.4, regularised Heaviside H(z) = 1 / (1 + exp(-z))) by gradient descent (eq. A.5)
// with periodic reinitialisation of phi to a signed distance. docs/levelset.md gives the
// discretisation, the sign convention and the speed-ups (a narrow band held as a pixel list, means
// as running sums, reinitialisation within the band only, normalised step).
#pragma once

#include <opencv2/core.hpp>

namespace toolframe::levelset {

struct ChanVeseOptions {
  double mu = 10.0;             // weight of the length term; grey levels 0..255 squared per pixel
  double lambda_inside = 1.0;   // lambda_i
  double lambda_outside = 1.0;  // lambda_o
  int max_iterations = 400;
  // The descent step, normalised: the 90th percentile of the band's speeds moves the contour this
  // far (px) per iteration, and no point moves farther (a CFL-like bound; the energy's gradient is
  // otherwise in grey levels squared).
  double step_px = 0.5;
  int reinitialise_every = 4;   // phi back to a signed distance every k iterations (>= 1)
  double narrow_band_px = 3.0;  // update only where |phi| < band (> step_px * reinitialise_every)
  // Converged when the inside masks `stable_iterations` iterations apart differ in at most 2 % of
  // the contour's length (at least 1 px): at the optimum the descent makes boundary pixels flicker.
  int stable_iterations = 6;
  // true: the contour may only shrink (pixels outside the initial contour stay outside), as when
  // the initial contour is a boundary "expanded to ensure the object is inside" (paper 1, sec. 3).
  bool shrink_only = false;
  // Non-empty (CV_8UC1, the image's size): the image domain Omega of eqs. A.2-A.4 is restricted to
  // its non-zero pixels; the means and the energy ignore the rest and the contour never leaves it.
  cv::Mat domain;
  // Non-empty (CV_8UC1, the image's size): these pixels stay inside whatever the descent says
  // (a core the contour may not cross, e.g. an eroded region known to be the object).
  cv::Mat keep_inside;
  // true: result.phi is the signed distance over the whole image (band values kept) and
  // result.energy is computed. false: both are skipped (two full-image distance transforms and an
  // exp per pixel, the larger part of a short run): result.phi is exact only within
  // narrow_band_px + 2 px of the contour and clamped to +-(that + 0.5) beyond; result.energy = NaN.
  bool full_outputs = true;
};

struct ChanVeseResult {
  cv::Mat1b inside;  // 255 inside the final contour, 0 outside
  cv::Mat1f phi;     // the final level-set function: < 0 inside, signed distance in px
  int iterations = 0;
  bool converged = false;
  double c_inside = 0.0, c_outside = 0.0;  // final mean intensities
  double energy = 0.0;                     // ChanVeseEnergy of the final phi
};

// `grey`: CV_8UC1 or CV_32FC1 (grey levels, 0..255 scale); `initial_inside`: CV_8UC1, non-zero
// inside the initial contour, same size. Throws std::invalid_argument on a size or type mismatch,
// an empty image, an initial contour that is empty or covers everything, or bad options.
ChanVeseResult ChanVese(const cv::Mat& grey, const cv::Mat& initial_inside,
                        const ChanVeseOptions& options = {});

// The same descent done the straightforward way (whole-image means, speed, reinitialisation by two
// full distance transforms every `reinitialise_every` iterations): the reference the tests hold
// ChanVese to. Same arguments and results; slower (docs/levelset.md: 1.6x on long contours, 5x on
// the detector's windows). `full_outputs` is ignored (always true).
ChanVeseResult ChanVeseReference(const cv::Mat& grey, const cv::Mat& initial_inside,
                                 const ChanVeseOptions& options = {});

// Eq. A.1 with H(-phi) as the inside indicator (phi < 0 inside), c_in and c_out the
// H-weighted means (eqs. A.3-A.4), Length = sum |grad H(-phi)| (eq. A.2, central differences).
double ChanVeseEnergy(const cv::Mat1f& grey, const cv::Mat1f& phi, const ChanVeseOptions& options);

// A signed distance (px) to the boundary of `inside` (non-zero = inside): negative inside,
// +-0.5 at the pixels on either side of the boundary.
cv::Mat1f SignedDistance(const cv::Mat1b& inside);

// Intersection over union of two masks (non-zero = set); 1 when both are empty.
double MaskIoU(const cv::Mat1b& a, const cv::Mat1b& b);

}  // namespace toolframe::levelset
