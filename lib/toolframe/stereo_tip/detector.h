// Paper 1's stereo drill-bit detector (sec. 3, 4.1; docs/stereo-tip.md): per frame, disparity,
// segmentation by depth discontinuity, the tool's region picked at the hand, a Chan-Vese level set,
// tip and axis, the second point on the bit by the rectangle aspect ratio, 3D, sanity checks and
// hand_from_tip. OpenCV-free interface.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "toolframe/core/rigid3.h"
#include "toolframe/dataset/dataset.h"

namespace toolframe::stereo_tip {

// Semi-global matching (cv::StereoSGBM), defaults chosen by measurement (docs/stereo-tip.md: the
// synthetic tuning sets and the Middlebury pairs agree on block 3 / P2 12).
struct DisparityOptions {
  int block_size = 3;          // odd, 3..11
  int p1_per_channel_px = 8;   // P1 = this * block_size^2
  int p2_per_channel_px = 12;  // P2 = this * block_size^2 (OpenCV's example uses 32)
  int uniqueness_ratio = 10;   // percent
  int speckle_window = 100;    // px; 0 disables speckle filtering
  int speckle_range = 2;       // disparity levels (x16 internally)
  int disp12_max_diff = 1;     // left-right consistency, px; < 0 disables
  bool three_way = true;       // MODE_SGBM_3WAY (faster) instead of MODE_SGBM (5 directions)
  int downsample = 1;          // 1, or 2: half resolution (faster, loses thin bits)
};

// The second point in the grey image (stages.h, BitEndFromImage; docs/stereo-tip.md).
struct BitEndOptions {
  double min_edge_grey = 6.0;  // grey levels per pixel
  double edge_fraction = 0.4;  // of the profile's strongest edge
  int half_profile_px = 20;
};

// Following the bit beyond the depth region (stages.h, ExtendAlongBit; docs/stereo-tip.md).
struct BitExtensionOptions {
  double cone_deg = 30.0;  // directions searched around each of the three base directions
  double angle_step_deg = 2.0;
  int start_radius_px = 5;       // ray starts: the region's boundary pixels this near its end
  double max_length_px = 200.0;  // the detector sets it from the bit length prior
  double min_contrast_grey = 8.0;
  double max_cost_grey = 12.0;  // mean absolute left-right difference on the bit
  double distinct_ratio = 0.6;
  // The bit's centre stays this near its median grey level (or half its contrast, if more).
  double appearance_grey = 15.0;
  int max_gap_steps = 3;
  int min_run_px = 6;
};

struct DetectorOptions {
  DisparityOptions disparity;
  // toolframe's step 3b: the bit followed in both images beyond the depth region's end.
  bool extend_bit = true;
  // toolframe's step 5e: the second point's rectangle measured on the depth region's
  // cross-sections trimmed to the grey image's outermost edges within them (SGBM fattens a thin
  // bit near its chuck); the decision (the aspect ratio) stays the region's. Off: the paper's.
  bool image_trimmed_width = true;
  BitExtensionOptions extension;
  // The working window: a square around the target's pixel, this many bit lengths (the dataset's
  // tool prior, else bit_length_m, else 0.1 m) either side, and depths within depth_margin_m of
  // the target's. The tip is the contour point closest to the target (sec. 3), so it lies in it.
  double window_bit_lengths = 2.2;
  double depth_margin_m = 0.15;
  // Segmentation: a disparity step above this (px, full resolution) between neighbours is a
  // depth discontinuity.
  double depth_jump_px = 1.5;
  int depth_gap_px = 3;  // neighbours this far apart are linked too (bridges holes in a thin bit)
  // The tool's region (stages.h, PickToolRegion): of the regions of at least min_region_px
  // pixels, leaving out the target's block (over 20 % of its points within target_radius_m of the
  // target), of those within hand_reach_m of the hand the one with the least sum of distances to
  // hand and target.
  double hand_reach_m = 0.45;
  double target_radius_m = 0.015;
  int min_region_px = 100;
  // Level set (Appendix A): the region dilated by expand_px, then shrunk.
  int expand_px = 8;
  // The level set's image domain: the expanded region and a ring this wide around it (0: the
  // whole working window, as in the paper; docs/stereo-tip.md says why the ring is the default).
  int levelset_ring_px = 12;
  // > 0: the region eroded by this many pixels stays inside (the level set trims the depth
  // boundary's fattening but cannot remove a thin bit the depth found; 0: unconstrained).
  int levelset_core_px = 2;
  // > 0: the level set works only within a disc of this many bit lengths around the region's
  // end nearest the target (the bit against its local background); 0: on the whole region.
  double levelset_disc_bit_lengths = 1.3;
  double mu = 10.0, lambda_inside = 1.0, lambda_outside = 1.0;
  int levelset_max_iterations = 300;
  // The level set of Appendix A on the region (true), or the depth region itself as the contour
  // (false, the default: measured, docs/stereo-tip.md "Why the level set is off by default").
  bool levelset = false;
  // Second point and the decision (sec. 4.1).
  double aspect_threshold = 2.0;
  // Step 5b: the axis refitted through the bit's cross-section centres up to the second point.
  bool centre_line_axis = true;
  // Step 5d: the refitted axis walked on along the contour (within this many px across it; 0:
  // off) and the second point sought again along it.
  int axis_walk_tolerance_px = 2;
  // ... only for an axis at least this far from the image rows (along them SGBM's depth on the
  // bit is unreliable, and the too-short second point's check i was what rejected it).
  double axis_walk_min_row_angle_deg = 20.0;
  // The right image's tip and axis refined the same way (steps 5b, 5d) before check ii.
  bool refine_right_axis = true;
  // When the largest ratio's location is not a plausible bit length away (sanity check i), the
  // next local maximum of the ratio (above the threshold) that is.
  bool second_point_by_length = false;
  // Step 5c (off: measured, docs/stereo-tip.md): where the depth region's second point fails
  // check i, the grey image's (BitEndFromImage) when it passes.
  bool second_point_from_image = false;
  BitEndOptions bit_end;
  // The contour closed (morphologically) by a disc of this radius before the geometry: notches of
  // a thin bit's matched mask would cut its longest inside line short.
  int contour_close_px = 2;
  // 3D: "disparity" (tip and second point through the disparity along the bit, the paper's
  // choice) or "both-images" (the tip and axis found in the right image too, triangulated).
  std::string depth_from = "disparity";
  // Step 6: both 3D points moved away from the camera by this many bit radii (the dataset's
  // tip_diameter_m / 2; skipped without one): the matched depth is the bit's near surface's.
  double surface_to_axis_radii = 0.785;  // pi / 4: a cylinder's visible half, averaged
  // Sanity checks (sec. 4.1): the two points' distance within [min, max]_length_fraction of the bit
  // length (from the dataset's tool prior, else this; <= 0: unknown, check skipped); their
  // reprojection onto the right image within these of the tip and axis found there.
  double bit_length_m = 0.0;
  // Check i's bounds, fractions of the bit length (the paper's: 2/3 and 4/3).
  double min_length_fraction = 2.0 / 3.0;
  double max_length_fraction = 4.0 / 3.0;
  // toolframe's: where the bit's visible part ends at the robot's own hand (the dataset's
  // robot.hand_shapes; Detection::bit_ends_at_hand), the rest of it is hidden and check i's lower
  // bound is this fraction instead (<= 0: the hand is not consulted; docs/stereo-tip.md).
  double min_length_fraction_at_hand = 0.4;
  // toolframe's: the matched points on the robot's hand (robot.hand_shapes) dropped before the
  // segmentation, so that a tool held against the fingers does not merge with them
  // (DropHandPixels; docs/stereo-tip.md).
  bool drop_hand_pixels = true;
  double reprojection_tolerance_px = 4.0;
  // toolframe's third check: beyond the tip along the axis nothing is nearer by more than this
  // (m); 0 disables it.
  double occlusion_margin_m = 0.05;
  // toolframe's fourth check: the bit's width (the second point's rectangle at the tip's depth) at
  // most this many times the dataset's tip_diameter_m; 0 (or no diameter given) skips it.
  double max_width_diameters = 6.0;
  // toolframe's fifth check: the tip at least this many px inside the rectified images (a bit
  // cut off by the image's edge ends there); 0 disables it.
  double border_margin_px = 4.0;
  double axis_tolerance_deg = 10.0;
  int threads = 1;
  // Non-empty: writes each frame's stages there as PNGs (<id>_disparity, _region, _initial,
  // _contour, _right_contour) for inspection.
  std::string debug_dir;

  std::string Problem() const;  // "--flag: reason", or ""
};

struct StageTimesMs {
  // levelset: the left contour (0 without --levelset); right: carrying the contour to the right
  // image and finding the tip and axis there (sanity check ii).
  double load = 0, disparity = 0, segmentation = 0, levelset = 0, extension = 0, right = 0,
         geometry = 0, total = 0;
};

enum class Status { kFound, kNotFound, kRejected, kFailed };
const char* StatusName(Status status);  // "found", "not found", "rejected", "failed"

// One frame's result. Pixels are in the dataset's (raw) images; points in the left camera frame
// (the frame camera_from_hand refers to) and in the hand frame.
struct Detection {
  std::string frame_id, grasp;
  Status status = Status::kFailed;
  std::string reason;         // why not found / rejected / failed; empty when found
  bool has_geometry = false;  // tip, axis and aspect ratio were computed
  Eigen::Vector2d tip_px_left = Eigen::Vector2d::Zero(), second_px_left = Eigen::Vector2d::Zero();
  bool has_right = false;  // tip and axis found in the right image
  Eigen::Vector2d tip_px_right = Eigen::Vector2d::Zero(), second_px_right = Eigen::Vector2d::Zero();
  double aspect_ratio = 0.0;
  bool has_3d = false;
  bool checks_passed = false;  // the sanity checks (independent of the aspect threshold)
  std::string check_reason;    // the first failed check
  Eigen::Vector3d tip_in_camera = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_in_camera = Eigen::Vector3d::UnitZ();  // unit, out of the tip
  double measured_length_m = 0.0;  // between the tip and the second point
  bool bit_ends_at_hand = false;   // the visible bit ends at the robot's hand (check i relaxed)
  std::optional<Rigid3> hand_from_tip;
  StageTimesMs times;
};

// Runs the detector on every stereo frame of the dataset (frames of other sensors are skipped),
// in frame order, with options.threads workers. Never throws for a frame's problem: it becomes a
// kFailed record with the reason. `overlays_dir` non-empty: writes <id>.png overlays there.
std::vector<Detection> DetectAll(const dataset::Dataset& dataset, const DetectorOptions& options,
                                 const std::string& overlays_dir = "");

}  // namespace toolframe::stereo_tip
