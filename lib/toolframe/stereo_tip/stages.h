// The stages of paper 1's drill-bit detector (sec. 3 and 4.1), each a function of images and
// geometry so that it can be tested alone. OpenCV types: include only in the detector and tests
// (detector.h is the OpenCV-free interface). All pixels here are in the rectified images.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "toolframe/levelset/chan_vese.h"
#include "toolframe/stereo_tip/detector.h"

namespace toolframe::stereo_tip {

// Disparity (px, full resolution) over `roi` of the rectified left image, NaN where SGBM gives
// none; the search spans [min_disparity_px, max_disparity_px]. The right image is read from
// roi.x - max_disparity_px on, so pixels at the ROI's left edge still have their match.
cv::Mat1f ComputeDisparity(const cv::Mat1b& left, const cv::Mat1b& right, const cv::Rect& roi,
                           double min_disparity_px, double max_disparity_px,
                           const DisparityOptions& options);

// Segmentation by depth discontinuity: regions of valid (non-NaN) disparity where pixels up to
// `gap_px` apart are linked when their disparities differ by at most jump_px * max(1, distance / 2)
// (gap_px = 1: plain 4-connectivity); pixels without disparity are label 0. Returns CV_32S labels
// 1..n.
cv::Mat1i SegmentByDepth(const cv::Mat1f& disparity, double jump_px, int gap_px, int* count);

// The tool's region among the labels of at least `min_pixels` (3D points from the disparity
// through `q`, the disparity-to-depth matrix, at pixel + roi_origin; hand and target in the same
// rectified frame): leaving out those with more than 20 % of their points within
// `target_radius_m` of the target (its own block), of those reaching within `hand_reach_m` of the
// hand, the one best bridging hand and target: the least sum of its distance to the hand and to
// the target (each the 5th percentile over its points). Empty mask when none qualifies.
struct RegionChoice {
  int label = 0;
  double hand_distance_m = 0;
};
cv::Mat1b PickToolRegion(const cv::Mat1i& labels, int count, const cv::Mat1f& disparity,
                         const cv::Point& roi_origin, const Eigen::Matrix4d& q,
                         const Eigen::Vector3d& hand, const Eigen::Vector3d& target,
                         double hand_reach_m, double target_radius_m, int min_pixels,
                         RegionChoice* choice = nullptr);

// The boundary pixels of a mask (mask pixels with a 4-neighbour outside it or on the image edge).
std::vector<cv::Point> BoundaryPixels(const cv::Mat1b& mask);

// The first of `pixels` nearest to `to_px` (precondition: not empty).
cv::Point NearestPixel(const std::vector<cv::Point>& pixels, const Eigen::Vector2d& to_px);

// True when the segment a->b lies inside the mask (sampled every half pixel).
bool SegmentInside(const cv::Mat1b& mask, const Eigen::Vector2d& a, const Eigen::Vector2d& b);

struct TipAndAxis {
  Eigen::Vector2d tip_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d direction = Eigen::Vector2d::UnitX();  // unit, from the tip into the tool
  double length_px = 0.0;                                // the longest inside line
};
// Tip = the boundary pixel closest to `target_px`; axis = the longest line from the tip to any
// boundary pixel lying entirely inside the mask (paper 1, Fig. 8). nullopt for an empty mask or
// when no line is longer than 2 px.
std::optional<TipAndAxis> FindTipAndAxis(const cv::Mat1b& mask, const Eigen::Vector2d& target_px);

struct SecondPoint {
  Eigen::Vector2d px = Eigen::Vector2d::Zero();
  double distance_px = 0.0;   // from the tip along the axis
  double width_px = 0.0;      // the tight rectangle's width up to there
  double aspect_ratio = 0.0;  // distance / width
};
// The tight rectangle between the tip and a candidate location along the axis encloses the
// mask's cross-sections up to there; the location maximising length / width is where the bit
// leaves the chuck (paper 1, sec. 4.1). Candidates from `min_distance_px` to the axis length.
SecondPoint FindSecondPoint(const cv::Mat1b& mask, const TipAndAxis& axis,
                            double min_distance_px = 6.0, const cv::Mat1b* grey = nullptr);
// With `grey` (the window's grey image), step 5e (toolframe's, docs/stereo-tip.md): each
// cross-section's width is at most the distance between the grey image's outermost edges within
// it (ImageWidthInRun), since SGBM fattens a thin bit near its chuck and the widening would
// otherwise place the second point mid-bit.
// Every local maximum of that ratio along the axis (each the last location before a widening),
// largest ratio first; FindSecondPoint is the first.
std::vector<SecondPoint> SecondPointCandidates(const cv::Mat1b& mask, const TipAndAxis& axis,
                                               double min_distance_px = 6.0,
                                               const cv::Mat1b* grey = nullptr);

// Step 5e's width of the grey image across the mask's run [lo, hi] (px from c along the unit
// normal n, CrossSection's): the distance between the outermost local maxima of the profile's
// slope within the run widened by 1 px that reach max(8 grey levels per px, 0.4 x the strongest
// slope there), whole pixels; -1 without two such edges 2 px apart or outside the image. The
// outermost, so that a lit cylinder's shading inside its silhouette does not narrow it; clutter
// inside a fattened run leaves its edges outermost and the run untrimmed.
double ImageWidthInRun(const cv::Mat1b& grey, const Eigen::Vector2d& c, const Eigen::Vector2d& n,
                       double lo, double hi);

// toolframe's step 5b: the axis refitted through the centres of the mask's cross-sections from
// the tip to `length_px` along it (least squares, one round of 3-MAD rejection), the tip moved
// across onto that line: the longest inside line runs corner to corner of a fattened bit. The
// input unchanged with fewer than 5 cross-sections.
TipAndAxis CentreLineAxis(const cv::Mat1b& mask, const TipAndAxis& axis, double length_px);

// toolframe's step 5c (docs/stereo-tip.md, "Step 5c, the second point in the image"): the
// paper's tight rectangle (FindSecondPoint) measured on the grey image's cross-sections instead
// of the depth region's, which semi-global matching fattens around a thin bit. At each step t
// along the axis (1 px, to `max_distance_px` or the image's border) the left image's profile
// across it (averaged over 3 px along it) gives the width between the nearest edges on either
// side, an edge being a local maximum of the profile's slope of at least max(`min_edge_grey`,
// `edge_fraction` x the profile's strongest): a silhouette, not a cylinder's shading. Widths
// pass a 5-step median (clutter crossing the bit); the rectangle's width up to t is their
// running maximum, and the location maximising t / width is returned (nullopt with fewer than 8
// steps). (Options in detector.h.)
std::optional<SecondPoint> BitEndFromImage(const cv::Mat1b& grey, const TipAndAxis& axis,
                                           double max_distance_px,
                                           const BitEndOptions& options = {});

// How far the axis runs along the mask from the tip: the last t at which the mask has a pixel
// within `tolerance_px` across the axis, a single step without one bridged (step 5d,
// docs/stereo-tip.md). The longest inside line stops where a thin bit's contour wiggles by a
// pixel or two; this does not.
double WalkAlongAxis(const cv::Mat1b& mask, const TipAndAxis& axis, int tolerance_px);

// Steps 5b and 5d: the axis refitted through the centre line up to the second point
// (CentreLineAxis); then, with `walk_tolerance_px` > 0, walked on along the mask
// (WalkAlongAxis), the second point sought again along it (FindSecondPoint), and refitted,
// while the second point moves further (at most 3 rounds), unless the axis is within
// `walk_min_row_angle_deg` of the image rows. `second->px` ends on the final axis.
void RefineAxis(const cv::Mat1b& mask, int walk_tolerance_px, double walk_min_row_angle_deg,
                TipAndAxis* axis, SecondPoint* second, const cv::Mat1b* grey = nullptr);

// Robust disparity at distances t along the axis from the tip: a line d(t) = a + b t fitted to
// the disparities of the mask's pixels along the segment [0, second.distance_px] (median of a 3 px
// cross-section at each step, two rounds of rejection beyond 3 MAD). nullopt with fewer than 5
// samples.
std::optional<Eigen::Vector2d> DisparityAlongAxis(const cv::Mat1f& disparity, const cv::Mat1b& mask,
                                                  const TipAndAxis& axis, double length_px);

// toolframe's step 3b (docs/stereo-tip.md, "Step 3b, following the bit"): a drill bit is a few
// pixels wide, and semi-global matching often loses it, or breaks it, in front of a background at
// another depth, while both images still show it. From the region's boundary pixels near its end
// nearest the target, rays within `cone_deg` of three directions (the region's local axis there,
// its whole axis, and towards the target) are followed one pixel at a time outside the region, in
// both rectified images. A step belongs to the bit when (a) the centre of its last two
// cross-sections differs from both sides by at least `min_contrast_grey` and, once three steps
// are on the bit, stays within max(`appearance_grey`, half the contrast) of their median; (b) a
// 5 x 3 patch trailing the step matches the right image at a disparity within 1 px of the last
// step's (from the region's at its end) with a mean absolute difference of at most
// `max_cost_grey`; (c) where SGBM's disparity there differs by more than 2 px, the match costs at
// most `distinct_ratio` of the match at SGBM's, and, unless the ray is within 20 degrees of the
// rows (where a horizontal shift stays on the bit, and without SGBM's disparity the step fails),
// of the match with the right patch shifted off the bit. A ray ends after more than
// `max_gap_steps` failed steps; the longest with at least 70 % of its steps on the bit wins, and
// one shorter than `min_run_px` is no extension. (Options in detector.h.)
struct BitExtension {
  Eigen::Vector2d start_px = Eigen::Vector2d::Zero(), end_px = Eigen::Vector2d::Zero();  // ROI
  std::vector<Eigen::Vector3d> samples;  // (x, y, disparity) of the steps on the bit, ROI pixels
  double length_px = 0.0;
};
// `left` and `right` are the whole rectified images, the others the working window's (origin
// `roi_origin`); `disparity` is the window's SGBM disparity (the region's start disparity).
std::optional<BitExtension> ExtendAlongBit(const cv::Mat1b& left, const cv::Mat1b& right,
                                           const cv::Point& roi_origin, const cv::Mat1b& region,
                                           const cv::Mat1f& disparity,
                                           const Eigen::Vector2d& target_px,
                                           const BitExtensionOptions& options);

// Step 3b's result drawn into the window's contour and disparity map: each step 3 x 3 with its
// disparity, the segment 3 px wide, and every pixel outside the region within `reach_px` of the
// segment (what the line and the contour's closing may add) given its nearest step's disparity.
// SGBM's there is what lost the bit (the background's, or the target's beside the tip), and the
// right image's region is carried over by these disparities (docs/stereo-tip.md, step 3b).
void DrawExtension(const BitExtension& extension, int reach_px, cv::Mat1b* contour,
                   cv::Mat1f* disparity);

// toolframe's, before step 2: the robot's own hand is no tool. Every matched point of a window's
// disparity map (`disparity`, its top-left pixel at `origin` in the rectified left image) that lies
// on the hand's shapes, at or behind where its ray enters them (grown by 5 mm) less 1 cm, is set to
// NaN; a tool held against the fingers then no longer merges with them in the segmentation. `Q`
// the rectified pair's disparity-to-depth matrix (fx = fy), `rectified_from_camera` R1. Only the
// pixels within the boxes' projected bounds are tested (a capsule, or a box reaching behind the
// camera: the whole window). Returns how many were dropped. docs/stereo-tip.md, "Held-out tool".
int DropHandPixels(const Eigen::Matrix4d& Q, const Eigen::Matrix3d& rectified_from_camera,
                   const cv::Point& origin, const Rigid3& camera_from_hand,
                   const std::vector<dataset::HandShape>& hand, cv::Mat1f* disparity);

// toolframe's, for check i: whether a bit's visible part ends at the robot's own hand, so that
// the hand hides the rest of it (a tool held close to its tip: a screwdriver's shaft in front of
// the fingers) and the measured length is only a lower bound of the bit's. All in the (raw) left
// camera's frame: `beyond_ray` the ray through the pixel just beyond the second point along the
// axis, `second_distance_m` the second point's distance from the camera, `tip_in_camera` the tip.
// True when the ray beyond meets the hand's shapes (grown by 5 mm) no more than 2 cm behind the
// second point, the tip's own ray does not (a finger, elongated and ending at the palm, is no
// bit), and the axis lies at least 20 degrees from the image rows (`row_angle_deg`; along them
// the depth along the bit is unreliable, as for step 5d, and a shorter visible part makes its
// direction worse). docs/stereo-tip.md, "Check i at the hand".
bool BitEndsAtHand(const Rigid3& camera_from_hand, const std::vector<dataset::HandShape>& hand,
                   const Eigen::Vector3d& beyond_ray, double second_distance_m,
                   const Eigen::Vector3d& tip_in_camera, double row_angle_deg);

}  // namespace toolframe::stereo_tip
