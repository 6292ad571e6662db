// `toolframe flap`: paper 3's flap tracker and kinematics estimate over a dataset of rgbd frames
// (docs/flap.md). Per frame: the tool's points, normals, the normal histogram's parts, a plane per
// part (stages.h, in parallel over frames); then per grasp, in time order: which part is the handle
// and which the flap, the hinge axis from the flap's planes so far (a causal estimate, as a
// controller would have it), the flap angle by the Kalman filter of eqs. (4)-(6), L1 and L2; at the
// end of the grasp the axis from all its frames, written as a revolute joint.
#pragma once

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "toolframe/articulation/stages.h"
#include "toolframe/dataset/dataset.h"

namespace toolframe::articulation {

struct FlapOptions {
  CropOptions crop;
  NormalOptions normals;
  ClusterOptions clusters;
  AxisOptions axis;
  AngleFilterOptions filter;
  int bins = 11;  // the normal histogram's bins per axis (paper 3: 11 x 11)
  // The causal axis uses the flap planes of the last `axis_window` frames (0: all so far).
  int axis_window = 0;
  // The contact point's velocity: a least-squares line through its last `velocity_window`
  // positions (eq. 6's "smoothly filtered contact position").
  int velocity_window = 5;
  // A point of a single (unsplit) part counts as the flap's when it lies beyond the hinge by more
  // than this (once the axis is known): the flap parallel to the handle.
  double beyond_hinge_m = 0.01;
  // A part within this of the handle's normal (fixed in the hand frame) is the handle; any other
  // is the flap.
  double split_deg = 6.0;
  // The flap is the part the finger touches: a point within this of the contact (the finger's
  // capsule removes up to finger_radius_m around it).
  double flap_contact_m = 0.03;
  // Before the normals split, the flap is the plane of the points within contact_patch_m of the
  // contact (0: off), when it is tilted more than patch_min_deg from the handle.
  double contact_patch_m = 0.03;
  double patch_min_deg = 2.0;
  // With the axis known, the patch's plane is replaced by the plane of all tool points beyond the
  // hinge when the two agree within patch_face_deg (0: never).
  double patch_face_deg = 5.0;
  // The patch (and the face) only when seen within this of face-on: grazing planes are biased.
  double patch_max_view_deg = 60.0;
  // The angle's reference is the first frame's contact patch (the flap's face at rest, parallel
  // to the handle) when there is one; else the first frame's touched part, refined by the handle
  // planes seen apart from the flap.
  bool patch_reference = true;
  // Once the axis is known, the flap's plane is refit to the parts' points lying more than
  // refine_margin_m beyond the hinge (a spatial split, pure where the normals' split is mixed).
  bool refine_flap = true;
  // Each part keeps only its largest connected region on the pixel grid (a part is a normal
  // direction: parallel faces of clutter share it).
  bool largest_region = true;
  // A plane over handle and flap together (before they split) constrains the axis direction with
  // a normal sigma of at least this.
  double combined_sigma_deg = 1.0;
  // Offline: after the grasp, every frame's angle again with the final axis (the flap split at
  // the hinge), filtered forward and smoothed backward (Rauch-Tung-Striebel); false: the causal
  // filter's angles (paper 3's online estimate) only.
  bool smooth = true;
  double refine_margin_m = 0.015;
  // The flap must turn at least this far from the handle, or the grasp is "the flap never moved".
  double min_turn_deg = 10.0;
  int threads = 0;                 // 0: all cores
  std::filesystem::path overlays;  // "" = none; else one PNG per frame coloured by part
  std::string Problem() const;     // "--flag: reason", or ""
};

enum class FrameStatus { kOk, kFailed };

// What the camera saw in one frame (parallel stage).
struct Perception {
  FrameStatus status = FrameStatus::kOk;
  std::string reason;  // why kFailed
  int tool_points = 0;
  int normals = 0;
  NormalHistogram histogram;
  std::vector<Plane> parts;                   // camera frame, largest first
  std::vector<std::vector<int>> part_points;  // cloud indices per part
  std::vector<Eigen::Vector3f> part_xyz;  // the parts' points (camera frame), for the hinge split
  std::vector<std::size_t> part_begin;    // where each part's points start in part_xyz
  // Every tool point (camera frame): the contact's patch and the flap's face beyond the hinge are
  // fit to these, so a flap whose normals form no blob of their own (a narrow flap in the first
  // degrees, where the histogram has one blob) is still measured.
  std::vector<Eigen::Vector3f> tool_xyz;
  double crop_ms = 0, normals_ms = 0, histogram_ms = 0, planes_ms = 0, load_ms = 0;
};

struct FrameRecord {
  std::string frame_id, grasp;
  std::size_t frame_index = 0;
  double time_s = 0;
  FrameStatus status = FrameStatus::kOk;
  std::string reason;
  int tool_points = 0, parts = 0;
  std::optional<Plane> handle_plane, flap_plane;  // camera frame
  bool flap_visible = false;
  bool flap_parallel = false;  // one part, the flap's points found beyond the hinge
  Eigen::Vector3d flap_normal_in_camera = Eigen::Vector3d::Zero();  // measured, else predicted
  bool flap_normal_predicted = false;
  // The causal hinge estimate (frames so far), hand frame.
  bool axis_valid = false;
  Eigen::Vector3d axis_in_hand = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_point_in_hand_m = Eigen::Vector3d::Zero();
  double axis_spread_deg = 0;
  std::optional<double> theta_measured_rad;
  bool measurement_used = false;
  double theta_rad = 0, theta_sigma_rad = 0, theta_dot_rad_per_s = 0;
  double theta_causal_rad =
      0;                  // the causal filter's (eqs. 4-5 online); theta_rad when not smoothed
  bool smoothed = false;  // theta_rad is the offline smoother's
  std::optional<Eigen::Vector3d> l1_in_hand_m, l2_in_hand_m;
  std::array<double, 5> timings_ms{};  // load+crop, normals, histogram+segmentation, planes, track
  std::vector<int> histogram;          // bins x bins counts
  int histogram_bins = 0;
};

struct GraspResult {
  std::string grasp;
  bool usable = false;
  std::string reason;
  int frames = 0, frames_failed = 0, frames_flap_visible = 0;
  Eigen::Vector3d axis_in_hand = Eigen::Vector3d::UnitY();
  Eigen::Vector3d axis_point_in_hand_m = Eigen::Vector3d::Zero();  // the foot of the contact
  double axis_spread_deg = 0, axis_residual_m = 0;
  int planes_used = 0;
  Eigen::Vector3d contact0_in_hand_m = Eigen::Vector3d::Zero();  // the contact rotated to theta 0
  Eigen::Vector3d l1_in_hand_m = Eigen::Vector3d::Zero(), l2_in_hand_m = Eigen::Vector3d::Zero();
  double theta_min_rad = 0, theta_max_rad = 0, theta_last_rad = 0;
};

struct FlapRun {
  std::vector<FrameRecord> frames;  // the dataset's rgbd frames, in manifest order
  std::vector<GraspResult> grasps;  // in order of first appearance
};

// One frame's perception. Never throws for bad data: a frame that cannot be used is kFailed with
// the reason (the file and what is wrong).
Perception PerceiveFrame(const dataset::Dataset& dataset, const dataset::Frame& frame,
                         const FlapOptions& options);

// All rgbd frames. Throws InputError when the dataset has no rgbd frame.
FlapRun RunFlap(const dataset::Dataset& dataset, const FlapOptions& options);

}  // namespace toolframe::articulation
