// The Chan-Vese level set: shrinks a loose initial contour onto a shape (a disc, a thin bar
// attached to a block, as a drill bit on its chuck), lowers the energy, rejects bad input; the
// sparse scheme (ChanVese) reaches the contour of the straightforward one (ChanVeseReference).
#include "toolframe/levelset/chan_vese.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

namespace toolframe::levelset {
namespace {

// A dark background (60) with a bright shape (170), Gaussian noise sigma 20 (seeded).
cv::Mat1f Noisy(const cv::Mat1b& shape, std::uint64_t seed) {
  cv::Mat1f image(shape.size());
  for (int y = 0; y < shape.rows; ++y)
    for (int x = 0; x < shape.cols; ++x) image(y, x) = shape(y, x) ? 170.0f : 60.0f;
  cv::RNG rng(seed);
  cv::Mat1f noise(shape.size());
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 20.0);
  return image + noise;
}

cv::Mat1b Dilated(const cv::Mat1b& m, int px) {
  cv::Mat1b out;
  cv::dilate(m, out, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * px + 1, 2 * px + 1}));
  return out;
}

TEST(ChanVese, SignedDistanceIsHalfAPixelAtTheBoundary) {
  cv::Mat1b square(20, 20, uchar(0));
  square(cv::Rect(5, 5, 10, 10)).setTo(255);
  const cv::Mat1f phi = SignedDistance(square);
  EXPECT_FLOAT_EQ(phi(5, 5), -0.5f);  // inside, on the boundary
  EXPECT_FLOAT_EQ(phi(5, 4), 0.5f);   // outside, next to it
  EXPECT_FLOAT_EQ(phi(9, 9), -4.5f);  // 5 px from the nearest outside pixel
  EXPECT_FLOAT_EQ(phi(10, 0), 4.5f);
}

TEST(ChanVese, ShrinksALooseContourOntoADiscAndLowersTheEnergy) {
  cv::Mat1b disc(120, 140, uchar(0));
  cv::circle(disc, {70, 60}, 30, 255, cv::FILLED);
  const cv::Mat1f image = Noisy(disc, 7);
  const cv::Mat1b initial = Dilated(disc, 12);
  const ChanVeseOptions options;  // the paper's mu = 10, lambdas = 1
  const ChanVeseResult r = ChanVese(image, initial, options);
  EXPECT_TRUE(r.converged) << r.iterations;
  // 0.95: noise sigma 20 against a contrast of 110 leaves single-pixel errors along the edge
  // (the disc's perimeter is 6 % of its area).
  EXPECT_GT(MaskIoU(r.inside, disc), 0.95);
  EXPECT_LT(MaskIoU(initial, disc), 0.6);
  EXPECT_LT(r.energy, ChanVeseEnergy(image, SignedDistance(initial), options));
  EXPECT_NEAR(r.c_inside, 170.0, 3.0);  // means of ~2800 and ~14000 noisy pixels
  EXPECT_NEAR(r.c_outside, 60.0, 3.0);
}

TEST(ChanVese, KeepsAThinBarOnABlock) {
  // A 6 px wide, 60 px long bar protruding from a block: the drill bit from its chuck.
  cv::Mat1b shape(100, 160, uchar(0));
  shape(cv::Rect(20, 30, 50, 40)).setTo(255);
  shape(cv::Rect(70, 47, 60, 6)).setTo(255);
  const cv::Mat1f image = Noisy(shape, 11);
  const ChanVeseResult r = ChanVese(image, Dilated(shape, 8));
  EXPECT_GT(MaskIoU(r.inside, shape), 0.9);
  // The bar survives to its end: its last 10 px are still mostly inside.
  EXPECT_GT(cv::countNonZero(r.inside(cv::Rect(120, 47, 10, 6))), 45);
}

// ChanVese against ChanVeseReference from the same start. Both run the same descent; they differ
// only in the order of floating-point sums (running sums against whole-image means) and in the
// float rounding of the distances, so the contours may part by a pixel where the descent is
// balanced on a noisy edge. Tolerances: IoU >= 0.98 (a one-pixel disagreement along ~2 % of the
// contour of these shapes) and final energies (eq. A.1, ChanVeseEnergy) within 1 %.
void ExpectSameAsReference(const cv::Mat1f& image, const cv::Mat1b& initial,
                           const ChanVeseOptions& options) {
  const ChanVeseResult fast = ChanVese(image, initial, options);
  const ChanVeseResult reference = ChanVeseReference(image, initial, options);
  // The measured agreement, in the XML report (--gtest_output=xml).
  ::testing::Test::RecordProperty("iou", std::to_string(MaskIoU(fast.inside, reference.inside)));
  ::testing::Test::RecordProperty("energy_ratio", std::to_string(fast.energy / reference.energy));
  ::testing::Test::RecordProperty(
      "iterations", std::to_string(fast.iterations) + "/" + std::to_string(reference.iterations));
  EXPECT_GE(MaskIoU(fast.inside, reference.inside), 0.98)
      << "iterations " << fast.iterations << " vs " << reference.iterations;
  EXPECT_NEAR(fast.energy, reference.energy, 0.01 * reference.energy);
  // The energy of the sparse scheme's phi is the one of its own sharp mask's signed distance
  // with the band's values: recomputing it from result.phi gives the same number.
  EXPECT_DOUBLE_EQ(fast.energy, ChanVeseEnergy(image, fast.phi, options));
  EXPECT_EQ(fast.converged, reference.converged);
  // Means of the same partition up to the few differing pixels (of thousands): 0.5 grey levels.
  EXPECT_NEAR(fast.c_inside, reference.c_inside, 0.5);
  EXPECT_NEAR(fast.c_outside, reference.c_outside, 0.5);
}

TEST(ChanVese, SparseSchemeMatchesTheReferenceOnTheDisc) {
  cv::Mat1b disc(120, 140, uchar(0));
  cv::circle(disc, {70, 60}, 30, 255, cv::FILLED);
  ExpectSameAsReference(Noisy(disc, 7), Dilated(disc, 12), ChanVeseOptions{});
}

TEST(ChanVese, SparseSchemeMatchesTheReferenceOnTheBar) {
  cv::Mat1b shape(100, 160, uchar(0));
  shape(cv::Rect(20, 30, 50, 40)).setTo(255);
  shape(cv::Rect(70, 47, 60, 6)).setTo(255);
  ExpectSameAsReference(Noisy(shape, 11), Dilated(shape, 8), ChanVeseOptions{});
}

TEST(ChanVese, SparseSchemeMatchesTheReferenceAtAFixedIterationCount) {
  // Stopped half-way (30 iterations, no convergence test): the intermediate contours agree too.
  cv::Mat1b disc(120, 140, uchar(0));
  cv::circle(disc, {70, 60}, 30, 255, cv::FILLED);
  ChanVeseOptions options;
  options.max_iterations = 30;
  options.stable_iterations = 1000;
  ExpectSameAsReference(Noisy(disc, 7), Dilated(disc, 12), options);
}

TEST(ChanVese, SparseSchemeMatchesTheReferenceWithTheConstraints) {
  // shrink_only, a domain and a core that all contain (domain) or lie in (core) the initial
  // contour, as the detector uses them; the contour touches the image border (clamped stencil).
  cv::Mat1b shape(100, 160, uchar(0));
  shape(cv::Rect(0, 30, 70, 40)).setTo(255);
  shape(cv::Rect(70, 47, 60, 6)).setTo(255);
  const cv::Mat1b initial = Dilated(shape, 8);
  ChanVeseOptions options;
  options.shrink_only = true;
  options.domain = Dilated(initial, 10);
  options.keep_inside = cv::Mat1b(shape.size(), uchar(0));
  options.keep_inside(cv::Rect(10, 40, 20, 20)).setTo(255);
  const cv::Mat1f image = Noisy(shape, 13);
  ExpectSameAsReference(image, initial, options);
  const ChanVeseResult r = ChanVese(image, initial, options);
  EXPECT_EQ(cv::countNonZero(r.inside & ~initial), 0);  // shrink_only
  EXPECT_EQ(cv::countNonZero(options.keep_inside & ~r.inside), 0);
  EXPECT_GT(MaskIoU(r.inside, shape), 0.9);
}

TEST(ChanVese, SkipsTheFullOutputsOnRequest) {
  cv::Mat1b disc(120, 140, uchar(0));
  cv::circle(disc, {70, 60}, 30, 255, cv::FILLED);
  const cv::Mat1f image = Noisy(disc, 7);
  ChanVeseOptions options;
  const ChanVeseResult full = ChanVese(image, Dilated(disc, 12), options);
  options.full_outputs = false;
  const ChanVeseResult quick = ChanVese(image, Dilated(disc, 12), options);
  EXPECT_EQ(cv::countNonZero(full.inside != quick.inside), 0);  // the same computation
  EXPECT_EQ(full.iterations, quick.iterations);
  EXPECT_TRUE(std::isnan(quick.energy));
}

TEST(ChanVese, RejectsBadInput) {
  const cv::Mat1f image(10, 10, 0.0f);
  EXPECT_THROW(ChanVese(image, cv::Mat1b(10, 10, uchar(0))), std::invalid_argument);
  EXPECT_THROW(ChanVese(image, cv::Mat1b(10, 10, uchar(255))), std::invalid_argument);
  EXPECT_THROW(ChanVese(image, cv::Mat1b(9, 10, uchar(0))), std::invalid_argument);
  EXPECT_THROW(ChanVese(cv::Mat(10, 10, CV_16UC1, cv::Scalar(0)), cv::Mat1b(10, 10, uchar(0))),
               std::invalid_argument);
  ChanVeseOptions bad;
  bad.narrow_band_px = 1.0;  // narrower than 4 steps of 0.5 px
  cv::Mat1b some(10, 10, uchar(0));
  some(2, 2) = 255;
  EXPECT_THROW(ChanVese(image, some, bad), std::invalid_argument);
  EXPECT_THROW(ChanVeseReference(image, some, bad), std::invalid_argument);
}

}  // namespace
}  // namespace toolframe::levelset
