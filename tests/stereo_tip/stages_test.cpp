// The detector's stages on constructed images and masks with known answers.
#include "toolframe/stereo_tip/stages.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

namespace toolframe::stereo_tip {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// A bar 6 px wide and 80 px long (the bit) leaving a 40x40 block (the chuck) to the right, its
// free end at x = 40.
cv::Mat1b BitOnChuck() {
  cv::Mat1b m(100, 200, uchar(0));
  m(cv::Rect(40, 47, 80, 6)).setTo(255);
  m(cv::Rect(120, 30, 40, 40)).setTo(255);
  return m;
}

TEST(Stages, SegmentationBridgesSmallHolesButNotDepthJumps) {
  cv::Mat1f d(60, 120, 20.0f);                                   // background
  cv::Mat1f(20, 60, 50.0f).copyTo(d(cv::Rect(20, 20, 60, 20)));  // an object in front
  d(cv::Rect(49, 20, 2, 20)).setTo(kNaN);                        // a 2 px hole across it
  int count = 0;
  cv::Mat1i labels = SegmentByDepth(d, 1.5, 3, &count);
  EXPECT_EQ(count, 2);  // background and the object, bridged
  EXPECT_EQ(labels(30, 25), labels(30, 75));
  EXPECT_NE(labels(30, 25), labels(5, 5));
  EXPECT_EQ(labels(30, 49), 0);
  labels = SegmentByDepth(d, 1.5, 1, &count);  // plain 4-connectivity: the hole splits it
  EXPECT_EQ(count, 3);
  EXPECT_NE(labels(30, 25), labels(30, 75));
}

TEST(Stages, RegionPickedIsTheBridgeBetweenHandAndTarget) {
  // Rectified camera f = 500, c = (100, 50), baseline 0.1 m: disparity = 50 / z.
  Eigen::Matrix4d q;
  q << 1, 0, 0, -100, 0, 1, 0, -50, 0, 0, 0, 500, 0, 0, 1.0 / 0.1, 0;
  cv::Mat1i labels(100, 200, 0);
  cv::Mat1f disparity(100, 200, kNaN);
  auto put = [&](const cv::Rect& r, int label, double z) {
    labels(r).setTo(label);
    disparity(r).setTo(static_cast<float>(50.0 / z));
  };
  put(cv::Rect(60, 45, 100, 10), 1, 0.5);  // the tool, from near the hand to near the target
  put(cv::Rect(20, 45, 30, 30), 2, 0.5);   // the target's block, around the target
  put(cv::Rect(150, 80, 40, 15), 3, 0.5);  // clutter near the hand only
  const auto at = [](double u, double v, double z) {
    return Eigen::Vector3d((u - 100) * z / 500, (v - 50) * z / 500, z);
  };
  const Eigen::Vector3d target = at(35, 50, 0.5), hand = at(175, 50, 0.5);
  RegionChoice choice;
  const cv::Mat1b mask =
      PickToolRegion(labels, 3, disparity, {0, 0}, q, hand, target, 0.45, 0.015, 50, &choice);
  EXPECT_EQ(choice.label, 1);
  EXPECT_EQ(cv::countNonZero(mask), 1000);
  // Nothing reaches the hand: nothing is picked.
  EXPECT_EQ(cv::countNonZero(PickToolRegion(labels, 3, disparity, {0, 0}, q, at(100, 50, 3.0),
                                            target, 0.45, 0.015, 50)),
            0);
}

TEST(Stages, TipAxisAndSecondPointOfABitOnItsChuck) {
  const cv::Mat1b mask = BitOnChuck();
  const std::optional<TipAndAxis> axis = FindTipAndAxis(mask, {10.0, 50.0});
  ASSERT_TRUE(axis.has_value());
  // The tip: the boundary pixel nearest the target, on the bar's free end (x = 40).
  EXPECT_EQ(axis->tip_px.x(), 40.0);
  EXPECT_NEAR(axis->tip_px.y(), 50.0, 3.0);
  // The axis: along the bar into the chuck, within the bar's slenderness (6 / 120 rad ~ 3 deg).
  EXPECT_GT(axis->direction.x(), std::cos(3.5 * M_PI / 180));
  EXPECT_GT(axis->length_px, 110.0);
  const SecondPoint second = FindSecondPoint(mask, *axis);
  // Where the bar enters the chuck (x = 120), +-2 px; aspect = 80 / 6 within the pixel
  // quantisation of the width (+-1 px).
  EXPECT_NEAR(second.px.x(), 120.0, 2.0);
  EXPECT_NEAR(second.aspect_ratio, 80.0 / 6.0, 80.0 / 6.0 - 80.0 / 7.0);
}

// Step 5d: a bit 5 px wide and 80 px long going down from its free end (y = 20) into a chuck
// (y 100-140), its mask wiggling 3 px either way every 16 rows as a block-matched thin bit's
// does, so that no straight line from the tip stays inside it for long.
cv::Mat1b WigglingBitOnChuck() {
  cv::Mat1b m(160, 100, uchar(0));
  for (int k = 0; k < 5; ++k) {
    const int shift = k % 2 == 0 ? 0 : (k % 4 == 1 ? 3 : -3);
    m(cv::Rect(48 + shift, 20 + 16 * k, 5, 16)).setTo(255);
  }
  m(cv::Rect(30, 100, 40, 40)).setTo(255);
  return m;
}

TEST(Stages, TheAxisWalkedOnFindsTheChuckBeyondTheLongestInsideLine) {
  const cv::Mat1b mask = WigglingBitOnChuck();
  std::optional<TipAndAxis> axis = FindTipAndAxis(mask, {50.0, 0.0});
  ASSERT_TRUE(axis.has_value());
  EXPECT_NEAR(axis->tip_px.y(), 20.0, 1.0);
  // The paper's axis stops inside the bit, and so would its second point.
  ASSERT_LT(axis->length_px, 60.0);
  SecondPoint second = FindSecondPoint(mask, *axis);
  ASSERT_LT(second.distance_px, 60.0);
  // Walked within 2 px of the refitted centre line, the axis reaches through the chuck.
  RefineAxis(mask, 2, 20.0, &*axis, &second);
  EXPECT_GT(axis->length_px, 110.0);
  // The second point where the bit enters the chuck (y = 100), within 2 px of quantisation; the
  // axis within 3 degrees of the bit's (the wiggles average out across it).
  EXPECT_NEAR(second.px.y(), 100.0, 2.0);
  EXPECT_GT(axis->direction.y(), std::cos(3.0 * M_PI / 180));
  EXPECT_GT(second.aspect_ratio, 80.0 / 12.0);  // the widest wiggle: 5 + 2 x 3 px
  // Within 20 degrees of the rows the walk is not taken (docs/stereo-tip.md, step 5d).
  const cv::Mat1b turned = WigglingBitOnChuck().t();
  std::optional<TipAndAxis> row_axis = FindTipAndAxis(turned, {0.0, 50.0});
  ASSERT_TRUE(row_axis.has_value());
  SecondPoint row_second = FindSecondPoint(turned, *row_axis);
  const double before = row_second.distance_px;
  RefineAxis(turned, 2, 20.0, &*row_axis, &row_second);
  EXPECT_EQ(row_second.distance_px, before);
  // A walk along a mask within the tolerance: exactly to its last pixel (y = 139).
  TipAndAxis down;
  down.tip_px = Eigen::Vector2d(50, 20);
  down.direction = Eigen::Vector2d(0, 1);
  EXPECT_EQ(WalkAlongAxis(mask, down, 3), 119.0);
  EXPECT_LT(WalkAlongAxis(mask, down, 0), 20.0);
}

// Step 5e: a bright bit 5 px wide running right from its free end (x = 20) into a shaded chuck
// (x 90-130, 25 px wide) on a plain background, the depth region fattening the bit to 11 px over
// its last 25 px before the chuck, as semi-global matching does there.
struct FattenedBit {
  cv::Mat1b grey, mask;
};
FattenedBit FattenedBitOnChuck() {
  FattenedBit f;
  f.grey = cv::Mat1b(100, 160, uchar(90));
  f.grey(cv::Rect(20, 48, 70, 5)).setTo(200);
  // The chuck, a lit cylinder: 200 at its centre row, 40 levels darker at its rim.
  for (int x = 90; x < 130; ++x)
    for (int y = 38; y < 63; ++y)
      f.grey(y, x) = static_cast<uchar>(200 - 40 * std::abs(y - 50) / 12);
  f.mask = cv::Mat1b(f.grey.size(), uchar(0));
  f.mask(cv::Rect(20, 48, 45, 5)).setTo(255);
  f.mask(cv::Rect(65, 45, 25, 11)).setTo(255);
  f.mask(cv::Rect(90, 38, 40, 25)).setTo(255);
  return f;
}

TEST(Stages, TheImagesEdgesTrimAFattenedBitSoTheSecondPointReachesTheChuck) {
  const FattenedBit f = FattenedBitOnChuck();
  const std::optional<TipAndAxis> axis = FindTipAndAxis(f.mask, {0.0, 50.0});
  ASSERT_TRUE(axis.has_value());
  ASSERT_NEAR(axis->tip_px.x(), 20.0, 1.0);
  // The depth region's widths: the second point where the fattening starts (x = 65, +-2 px of
  // quantisation), short of the chuck.
  EXPECT_NEAR(FindSecondPoint(f.mask, *axis).px.x(), 65.0, 2.0);
  // Trimmed to the image's edges the bit stays 5 px wide up to the chuck (x = 90, +-2 px).
  const SecondPoint trimmed = FindSecondPoint(f.mask, *axis, 6.0, &f.grey);
  EXPECT_NEAR(trimmed.px.x(), 90.0, 2.0);
  EXPECT_GT(trimmed.aspect_ratio, 70.0 / 7.0);  // 5 px, +-1 px of edge quantisation either side
  // Across the chuck the shading's slope (5 levels per px) is no edge: the silhouette's width,
  // 25 px within 2, not the bright centre's.
  EXPECT_NEAR(ImageWidthInRun(f.grey, {110.0, 50.0}, {0.0, 1.0}, -12.0, 12.0), 25.0, 2.0);
  // Clutter inside the fattened run, a bright line 2 px above the bit (rows 45-46): its edge is
  // the outermost, and the width runs from it (44.5) to the bit's far edge (52.5), +-1 px, not
  // the bit's 5 px.
  cv::Mat1b cluttered = f.grey.clone();
  cluttered(cv::Rect(65, 45, 25, 2)).setTo(255);
  EXPECT_NEAR(ImageWidthInRun(cluttered, {75.0, 50.0}, {0.0, 1.0}, -5.0, 5.0), 8.0, 1.0);
  // No edge at all (the bit on a background of its own grey): no width, the region's is kept.
  const cv::Mat1b plain(100, 160, uchar(90));
  EXPECT_LT(ImageWidthInRun(plain, {75.0, 50.0}, {0.0, 1.0}, -5.0, 5.0), 0.0);
}

// Step 5c on a grey image: a bright bit 4 px wide and 70 px long leaving a shaded chuck 20 px
// wide (a ramp across it, as on a lit cylinder), over a blurred texture, a dark line crossing the
// bit, the whole turned by 25 degrees (bilinear, so no edge falls on the pixel grid).
TEST(Stages, TheImagesRectangleEndsWhereTheBitEntersTheChuck) {
  cv::RNG rng(5);  // reseeded: the same texture every run
  cv::Mat1b flat(160, 260);
  rng.fill(flat, cv::RNG::UNIFORM, 40, 140);
  cv::GaussianBlur(flat, flat, {0, 0}, 2.5);
  flat(cv::Rect(60, 78, 70, 4)).setTo(220);  // the bit, tip at x = 60
  for (int x = 130; x < 200; ++x)            // the chuck: rows 70..89, a ramp across
    for (int y = 70; y < 90; ++y) flat(y, x) = static_cast<uchar>(90 + 5 * (y - 70));
  cv::line(flat, {95, 60}, {100, 100}, 20, 2);  // clutter across the bit
  const cv::Point2f centre(60, 80);
  const cv::Mat rotation = cv::getRotationMatrix2D(centre, -25.0, 1.0);  // y down: +25 deg
  cv::Mat1b grey;
  cv::warpAffine(flat, grey, rotation, flat.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  TipAndAxis axis;
  axis.tip_px = {60, 80};
  const double a = 25.0 * M_PI / 180.0;
  axis.direction = {std::cos(a), std::sin(a)};
  axis.length_px = 120;
  const std::optional<SecondPoint> end = BitEndFromImage(grey, axis, 130.0);
  ASSERT_TRUE(end.has_value());
  // Where the bit enters the chuck, 70 px from the tip: +-3 px (the 3-step average along the
  // axis and the 5-step median blur the step by about 2 px).
  EXPECT_NEAR(end->distance_px, 70.0, 3.0);
  // 70 / 4 for a 4 px bit; the width is measured between slope peaks, so within 1 px of 4.
  EXPECT_GT(end->aspect_ratio, 70.0 / 5.0);
  EXPECT_LT(end->aspect_ratio, 70.0 / 3.0);
  // A bit twice as long, the chuck gone: the rectangle runs on past 100 px.
  flat(cv::Rect(130, 70, 70, 20)).setTo(90);
  flat(cv::Rect(60, 78, 140, 4)).setTo(220);
  cv::warpAffine(flat, grey, rotation, flat.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  const std::optional<SecondPoint> longer = BitEndFromImage(grey, axis, 130.0);
  ASSERT_TRUE(longer.has_value());
  EXPECT_GT(longer->distance_px, 100.0);
}

TEST(Stages, ABlobHasALowAspectRatio) {
  cv::Mat1b blob(100, 100, uchar(0));
  cv::circle(blob, {50, 50}, 25, 255, cv::FILLED);
  const std::optional<TipAndAxis> axis = FindTipAndAxis(blob, {0.0, 50.0});
  ASSERT_TRUE(axis.has_value());
  EXPECT_LT(FindSecondPoint(blob, *axis).aspect_ratio, 2.0);  // the paper's threshold
}

TEST(Stages, SegmentInsideSamplesEveryHalfPixel) {
  const cv::Mat1b mask = BitOnChuck();
  EXPECT_TRUE(SegmentInside(mask, {41, 50}, {150, 50}));
  EXPECT_FALSE(SegmentInside(mask, {41, 50}, {150, 35}));  // leaves the bar
  EXPECT_TRUE(FindTipAndAxis(cv::Mat1b(10, 10, uchar(0)), {0, 0}) == std::nullopt);
}

TEST(Stages, DisparityAlongTheBitIgnoresOutliers) {
  const cv::Mat1b mask = BitOnChuck();
  cv::Mat1f d(mask.size(), kNaN);
  for (int y = 0; y < d.rows; ++y)
    for (int x = 40; x < 160; ++x) d(y, x) = 60.0f + 0.05f * static_cast<float>(x - 40);
  d(cv::Rect(70, 45, 4, 10)).setTo(5.0f);  // a stretch of wrong matches
  TipAndAxis axis;
  axis.tip_px = {40, 50};
  axis.direction = {1, 0};
  axis.length_px = 120;
  const std::optional<Eigen::Vector2d> line = DisparityAlongAxis(d, mask, axis, 80);
  ASSERT_TRUE(line.has_value());
  // Exact data apart from the rejected outliers: the fit is exact to float rounding.
  EXPECT_NEAR((*line)(0), 60.0, 1e-3);
  EXPECT_NEAR((*line)(1), 0.05, 1e-5);
}

TEST(Stages, DisparityOfATexturedPlaneInFrontOfATexturedBackground) {
  cv::RNG rng(2026);  // reseeded: the texture is the same every run
  cv::Mat1b texture(200, 400);
  rng.fill(texture, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(texture, texture, {3, 3}, 0.8);
  // Right image: the background shifted by 20 px, the plane (x 200-280, y 60-140) by 50 px.
  cv::Mat1b left = texture.clone(), right(texture.size(), uchar(0));
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 400; ++x) right(y, x) = texture(y, std::min(399, x + 20));
  cv::Mat1b plane(80, 80);
  rng.fill(plane, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(plane, plane, {3, 3}, 0.8);
  plane.copyTo(left(cv::Rect(200, 60, 80, 80)));
  plane.copyTo(right(cv::Rect(150, 60, 80, 80)));
  DisparityOptions options;
  const cv::Rect roi(150, 20, 200, 160);
  const cv::Mat1f d = ComputeDisparity(left, right, roi, 0, 64, options);
  std::vector<float> on_plane, off_plane;
  for (int y = 70; y < 130; ++y)
    for (int x = 210; x < 270; ++x)
      if (!std::isnan(d(y - roi.y, x - roi.x))) on_plane.push_back(d(y - roi.y, x - roi.x));
  for (int y = 25; y < 50; ++y)
    for (int x = 160; x < 340; ++x)
      if (!std::isnan(d(y - roi.y, x - roi.x))) off_plane.push_back(d(y - roi.y, x - roi.x));
  ASSERT_GT(on_plane.size(), 3000u);  // of 3600: most pixels matched
  ASSERT_GT(off_plane.size(), 3500u);
  std::nth_element(on_plane.begin(), on_plane.begin() + on_plane.size() / 2, on_plane.end());
  std::nth_element(off_plane.begin(), off_plane.begin() + off_plane.size() / 2, off_plane.end());
  // Integer shifts of a random texture: SGBM's sub-pixel estimate within 0.25 px.
  EXPECT_NEAR(on_plane[on_plane.size() / 2], 50.0, 0.25);
  EXPECT_NEAR(off_plane[off_plane.size() / 2], 20.0, 0.25);
}

// A rectified pair: a textured background at disparity 20, a textured chuck (x 180-220, y 40-80)
// at disparity 50, and optionally a bright bit 5 px wide leaving it downwards to y = 160, at
// `bit_disparity`. The region is the chuck alone and SGBM's disparity 20 on the bit (lost).
struct BitScene {
  cv::Mat1b left, right, region;
  cv::Mat1f disparity;
};
BitScene MakeBitScene(bool with_bit, double bit_disparity) {
  cv::RNG rng(77);  // reseeded: the same textures every run
  cv::Mat1b background(240, 480), chuck(40, 40);
  rng.fill(background, cv::RNG::UNIFORM, 0, 160);
  rng.fill(chuck, cv::RNG::UNIFORM, 60, 200);
  cv::GaussianBlur(background, background, {3, 3}, 0.8);
  BitScene s;
  s.left = background.clone();
  s.right = cv::Mat1b(background.size(), uchar(0));
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 480; ++x) s.right(y, x) = background(y, std::min(479, x + 20));
  chuck.copyTo(s.left(cv::Rect(180, 40, 40, 40)));
  chuck.copyTo(s.right(cv::Rect(130, 40, 40, 40)));
  if (with_bit) {
    const int shift = static_cast<int>(std::lround(bit_disparity));
    s.left(cv::Rect(198, 80, 5, 80)).setTo(220);
    s.right(cv::Rect(198 - shift, 80, 5, 80)).setTo(220);
  }
  s.region = cv::Mat1b(background.size(), uchar(0));
  s.region(cv::Rect(180, 40, 40, 40)).setTo(255);
  s.disparity = cv::Mat1f(background.size(), 20.0f);
  s.disparity(cv::Rect(180, 40, 40, 40)).setTo(50.0f);
  return s;
}

TEST(Stages, TheBitIsFollowedInBothImagesBeyondTheDepthRegion) {
  const BitScene s = MakeBitScene(true, 50.0);
  const std::optional<BitExtension> e =
      ExtendAlongBit(s.left, s.right, {0, 0}, s.region, s.disparity, Eigen::Vector2d(200, 200), {});
  ASSERT_TRUE(e.has_value());
  // The bit's free end at y = 159 (its last row): the steps are whole pixels and the patch
  // trails the step, so within 2 px.
  EXPECT_NEAR(e->end_px.y(), 159.0, 2.0);
  EXPECT_NEAR(e->end_px.x(), 200.0, 2.0);
  ASSERT_FALSE(e->samples.empty());
  // The tracked disparity stays on the bit's (half-pixel steps).
  for (const Eigen::Vector3d& sample : e->samples) EXPECT_NEAR(sample.z(), 50.0, 1.0);
}

TEST(Stages, NoExtensionWithoutABitOrForALineAtTheBackgroundsDepth) {
  // No bit: the background matches at 20, not near the chuck's 50.
  const BitScene none = MakeBitScene(false, 0.0);
  EXPECT_FALSE(ExtendAlongBit(none.left, none.right, {0, 0}, none.region, none.disparity,
                              Eigen::Vector2d(200, 200), {})
                   .has_value());
  // A bright line at the background's depth (a mark on the wall behind): not the bit.
  const BitScene painted = MakeBitScene(true, 20.0);
  EXPECT_FALSE(ExtendAlongBit(painted.left, painted.right, {0, 0}, painted.region,
                              painted.disparity, Eigen::Vector2d(200, 200), {})
                   .has_value());
}

TEST(Stages, TheExtensionsCorridorTakesTheBitsDisparityNotSgbms) {
  // A region (the chuck) and an extension of 40 steps to the right at disparity 50, in a window
  // where SGBM gave 80 around the bit's end (the target beside the tip) and 20 elsewhere.
  cv::Mat1b contour(60, 120, uchar(0));
  contour(cv::Rect(0, 20, 30, 20)).setTo(255);
  cv::Mat1f disparity(contour.size(), 20.0f);
  disparity(cv::Rect(60, 20, 30, 20)).setTo(80.0f);
  disparity(cv::Rect(0, 20, 30, 20)).setTo(45.0f);
  BitExtension e;
  e.start_px = Eigen::Vector2d(29, 30);
  e.end_px = Eigen::Vector2d(69, 30);
  e.length_px = 40;
  for (int s = 1; s <= 40; ++s) e.samples.emplace_back(29 + s, 30, 50.0);
  DrawExtension(e, 4, &contour, &disparity);
  // The contour's closing (as the detector's, 2 px) adds pixels around the bit's end.
  cv::morphologyEx(contour, contour, cv::MORPH_CLOSE,
                   cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
  int outside = 0;
  for (int y = 0; y < contour.rows; ++y)
    for (int x = 30; x < contour.cols; ++x)
      if (contour(y, x)) {
        ++outside;
        // Exact: every such pixel is a copy of a step's disparity.
        EXPECT_EQ(disparity(y, x), 50.0f) << "at " << x << ", " << y;
      }
  EXPECT_GE(outside, 3 * 40);
  // The region keeps SGBM's.
  EXPECT_EQ(disparity(30, 10), 45.0f);
  EXPECT_EQ(disparity(25, 27), 45.0f);  // beyond the steps' own 3 x 3
}

// Check i at the hand (BitEndsAtHand): a finger box 2 cm wide in x, 10 cm tall in y and 2 cm deep
// around the hand's origin, the hand 0.5 m ahead with its axes the camera's; a bit along x whose
// visible part ends at the box's side (the second point 5 mm from it, the ray just beyond the
// second point entering the box grown by 5 mm), its tip 6 cm to the side. The thresholds (5 mm,
// 2 cm, 20 degrees) are the function's; the geometry is placed well inside or outside them.
TEST(Stages, ABitEndsAtTheHandWhenTheRayBeyondItMeetsTheHandAndTheTipsDoesNot) {
  std::vector<dataset::HandShape> hand(1);
  hand[0].kind = dataset::HandShape::Kind::kBox;
  hand[0].a_m = {-0.01, -0.05, -0.01};
  hand[0].b_m = {0.01, 0.05, 0.01};
  const auto at = [](double z) { return Rigid3(Eigen::Quaterniond::Identity(), {0, 0, z}); };
  const Eigen::Vector3d second(0.015, 0, 0.5), beyond(0.012, 0, 0.5), tip(0.06, 0, 0.5);
  EXPECT_TRUE(BitEndsAtHand(at(0.5), hand, beyond, second.norm(), tip, 90.0));
  // The hand in front of the bit (it hides the rest of it): still the bit's end.
  EXPECT_TRUE(BitEndsAtHand(at(0.4), hand, beyond, second.norm(), tip, 90.0));
  // Along the rows, no hand, the hand 10 cm behind the bit, or the ray beyond missing it: no.
  EXPECT_FALSE(BitEndsAtHand(at(0.5), hand, beyond, second.norm(), tip, 10.0));
  EXPECT_FALSE(BitEndsAtHand(at(0.5), {}, beyond, second.norm(), tip, 90.0));
  EXPECT_FALSE(BitEndsAtHand(at(0.6), hand, beyond, second.norm(), tip, 90.0));
  EXPECT_FALSE(
      BitEndsAtHand(at(0.5), hand, Eigen::Vector3d(0.03, 0, 0.5), second.norm(), tip, 90.0));
  // A "bit" whose tip lies on the hand (a finger ending at the palm): no.
  EXPECT_FALSE(
      BitEndsAtHand(at(0.5), hand, beyond, second.norm(), Eigen::Vector3d(0, 0.03, 0.52), 90.0));
}

// DropHandPixels: a rectified rig (f 600 px, centre (320, 240), baseline 0.1 m: z = 60 / d) and a
// hand box 4 cm square, its near face at z = 0.5 m, seen from straight ahead. A window of matched
// points at the hand's depth loses those on the box's image and keeps those beside it; matched
// points 5 cm in front of it (a tool before the fingers) are all kept. The box's image edge at
// z = 0.495 (the 5 mm margin) is 0.025 / 0.495 * 600 = 30.3 px from the centre: the pixels tested
// lie 5 px inside and outside it.
TEST(Stages, DropHandPixelsDropsThePointsOnTheHandAndKeepsThoseInFrontOfIt) {
  Eigen::Matrix4d q = Eigen::Matrix4d::Zero();
  q(0, 0) = q(1, 1) = 1;
  q(0, 3) = -320;
  q(1, 3) = -240;
  q(2, 3) = 600;
  q(3, 2) = 10;  // -1 / T_x with T_x = -0.1 m
  std::vector<dataset::HandShape> hand(1);
  hand[0].kind = dataset::HandShape::Kind::kBox;
  hand[0].a_m = {-0.02, -0.02, 0.0};
  hand[0].b_m = {0.02, 0.02, 0.02};
  const Rigid3 camera_from_hand(Eigen::Quaterniond::Identity(), {0, 0, 0.5});
  const cv::Point origin(220, 140);  // a 200 x 200 window centred on the image's centre
  cv::Mat1f at_hand(200, 200, static_cast<float>(60.0 / 0.5));
  const int dropped =
      DropHandPixels(q, Eigen::Matrix3d::Identity(), origin, camera_from_hand, hand, &at_hand);
  EXPECT_TRUE(std::isnan(at_hand(100, 100)));        // the centre
  EXPECT_TRUE(std::isnan(at_hand(100, 100 + 25)));   // 25 px out: on the box
  EXPECT_FALSE(std::isnan(at_hand(100, 100 + 35)));  // 35 px out: beside it
  EXPECT_FALSE(std::isnan(at_hand(0, 0)));
  // About the box's image, 61 px square (3721), up to the pixels on its edge.
  EXPECT_GT(dropped, 3400);
  EXPECT_LT(dropped, 4000);
  cv::Mat1f in_front(200, 200, static_cast<float>(60.0 / 0.45));
  EXPECT_EQ(
      DropHandPixels(q, Eigen::Matrix3d::Identity(), origin, camera_from_hand, hand, &in_front), 0);
}

}  // namespace
}  // namespace toolframe::stereo_tip
