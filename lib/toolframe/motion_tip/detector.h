// Paper 2's tool-tip detector (sec. III-A): the edges that move fast relative to the image's global
// motion, and on them a multiscale interest operator that responds to roughly convex ends (circles
// at some scale). OpenCV-free interface: the stages (stages.h) and the detector's .cpp use OpenCV.
// docs/motion-tip.md describes every stage, its options and how the votes are normalised.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "toolframe/dataset/dataset.h"

namespace toolframe::motion_tip {

struct EdgeOptions {
  double blur_sigma_px = 1.0;  // Gaussian smoothing before Canny and the block matching
  double canny_low = 30.0;     // on the 3x3 Sobel magnitude (L2) of the smoothed image
  double canny_high = 80.0;
  int max_edges = 6000;  // evenly thinned to at most this many edge pixels per frame
  // Gradients from the colour image: per pixel the channel with the largest gradient (the block
  // matching stays on grey): a pale point on a pale background of another hue (docs/motion-tip.md).
  // A grey image decoded in colour gives three equal channels, the grey gradients.
  bool colour = true;
};

struct MotionOptions {
  // "block": exhaustive block matching against the next frame's edge pixels (paper 2's method);
  // "lk": pyramidal Lucas-Kanade at the edge pixels, covariance from the window's structure tensor
  // (docs/motion-tip.md compares the two).
  std::string method = "block";
  // Block matching: an edge whose block matches at zero displacement within the noise (x 1.5) is
  // static and is not searched; the moving ones get the whole max_edges.
  bool static_gate = true;
  // With the gate: an edge that matches at zero displacement in the frame on the other side (the
  // one before) is static too. A background edge next to the moving tool is covered or uncovered
  // in one neighbour, not both; the tool's own edges move in both.
  bool static_either_neighbour = true;
  int lk_window_px = 15;
  int lk_levels = 3;
  int patch_radius_px = 3;    // (2r+1)^2 block
  int search_radius_px = 28;  // largest motion between two frames, px
  // The match must be an edge pixel of the next frame whose orientation (mod pi) is within this.
  double orientation_tolerance_deg = 30.0;
  // Image noise, grey levels: sets how sharply the matching-error surface is read as a likelihood
  // (the covariance).
  double noise_grey = 4.0;
  // Global model: iterations of reweighting and the Tukey constant (Mahalanobis units).
  int affine_iterations = 6;
  double tukey_c = 3.0;
  double max_weight = 60.0;  // the motion weight (a Mahalanobis distance) is capped at this
  // Grow a match's covariance by how much its SSD exceeds the noise's (off by default: the block
  // of a moving object's edge straddles a background that changes, so its SSD is high anyway).
  bool inflate_poor_matches = false;
};

struct InterestOptions {
  double min_radius_px = 3.0;    // smallest scale (circle radius), px
  int scales = 9;                // radii min_radius * sqrt(2)^s
  double bins_per_radius = 3.0;  // vote bins of max(1, r / this) px, blurred by one bin
  double min_response = 0.2;     // candidates weaker than this are dropped (normalised units)
  double weight_power = 1.0;     // each vote carries (weight - 2)^power
  bool speed_votes = false;      // votes carry the residual speed^power (edges with weight > 3)
  // Each bin's votes times (1 - |resultant of the voters' doubled normal angles| / votes)^power:
  // the ends of a structure (normals spread over an arc) kept, the ridge between a bar's two
  // parallel sides suppressed. 0: the paper's raw operator (docs/motion-tip.md).
  double end_power = 0.5;
};

struct DetectorOptions {
  EdgeOptions edges;
  MotionOptions motion;
  InterestOptions interest;
  // The robot's own hand and wrist, where a robot frame's candidates are dropped: a capsule in the
  // hand frame (radius 0: off). The default covers a parallel gripper's palm and fingers and the
  // wrist behind them: 8 cm around the segment from 20 cm behind the flange to 4 cm out of it; set
  // it to your robot. Demonstration frames have no hand pose.
  Eigen::Vector3d hand_exclusion_from_m = Eigen::Vector3d(0, 0, -0.2);
  Eigen::Vector3d hand_exclusion_to_m = Eigen::Vector3d(0, 0, 0.04);
  double hand_exclusion_radius_m = 0.08;
  // When the dataset describes the hand (robot.hand_shapes), those shapes, each grown by the
  // margin (the candidates on the hand's outline), replace the capsule above.
  bool use_dataset_hand_shapes = true;
  double hand_shape_margin_m = 0.01;
  // Robot frames: of the candidates at least this share of the strongest's response, the one
  // farthest in the image from the hand's origin first (0: the strongest, the paper's choice).
  // Distances within distal_tie_px of the farthest are a tie, won by the strongest.
  double distal_fraction = 0.1;
  double distal_tie_px = 3.0;
  // Only with a still camera: the global motion moves no image corner by more than this (px per
  // frame); otherwise the strongest.
  double distal_max_global_px = 0.5;
  // Robot frames with a hand pose: the chosen candidate's point carried along the tool's axis to
  // the last moving edge chained to it, at most axis_extend_px (stage 6c, toolframe's: the
  // operator's apex falls short of a thin, pointed end such as a pencil's). The axis is the local
  // orientation of the moving edges, needed axis_min_anisotropy times more across than along.
  bool extend_along_axis = true;
  double axis_extend_px = 15.0;
  double axis_min_anisotropy = 3.0;
  // Then on along the axis, at most axis_ridge_px, while the image shows a thin ridge of at least
  // axis_ridge_grey grey levels that has moved (the next frame differs there by half its contrast):
  // a point's last pixels, too faint for Canny (0: off; docs/motion-tip.md).
  double axis_ridge_grey = 6.0;
  double axis_ridge_px = 10.0;
  // Robot frames: the chosen candidate replaced by the larger-scale end it is a corner of, at
  // least end_min_ratio as strong (stage 6d, toolframe's: a hammer's face; 0: off), the corner
  // within end_max_offset of that end's radii of its apex.
  double end_min_ratio = 0.5;
  double end_max_offset = 1.2;
  int robot_candidates = 1;           // per frame with a hand pose (the first)
  int demonstration_candidates = 10;  // per demonstration frame (paper 2, sec. IV)
  int threads = 0;                    // workers over frames; 0: hardware concurrency
  std::string debug_dir;              // non-empty: each frame's motion-weighted edge map (PNG)
  std::string Problem() const;        // "--flag: reason" or ""
};

struct Candidate {
  // The tip: the apex of the end (the circle's centre moved by its radius toward the side its
  // voters lie on), or the centre when the voters surround it. In the image as recorded.
  Eigen::Vector2d px = Eigen::Vector2d::Zero();
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();  // the circle's centre (the vote peak)
  double scale_px = 0.0;                                // the circle's radius
  double response = 0.0;                                // normalised votes (docs/motion-tip.md)
};

struct StageTimesMs {
  double load = 0, edges = 0, motion = 0, affine = 0, weighting = 0, interest = 0, total = 0;
};

enum class Status { kFound, kNotFound, kFailed };
const char* StatusName(Status status);

struct Detection {
  std::string frame_id;
  std::string grasp;
  std::size_t frame_index = 0;
  bool demonstration = false;
  Status status = Status::kFailed;
  std::string reason;
  std::string paired_with;            // the frame the motion was measured against
  std::vector<Candidate> candidates;  // the chosen first, then strongest first
  int edges = 0;                      // edge pixels matched
  int moving_edges = 0;               // of those, outside the global model (weight > 3)
  // The global affine motion, px per frame: v = A (u, v, 1)^T, row-major 2x3.
  std::vector<double> global_affine;
  StageTimesMs times;
};

// The robot's hand as DetectAll sees it: the dataset's robot.hand_shapes grown by
// hand_shape_margin_m when given (and use_dataset_hand_shapes), otherwise the options' capsule
// (none when its radius is 0).
struct HandModel {
  std::vector<dataset::HandShape> shapes;  // in the hand frame
  double margin_m = 0.0;                   // added to every shape
};
HandModel HandModelFor(const dataset::Manifest& manifest, const DetectorOptions& options);

// Whether the ray from the camera's centre along `ray_in_camera` (any length, e.g. (x, y, 1)
// normalised coordinates) meets one of the hand's shapes in front of the camera.
bool RayMeetsHand(const Rigid3& camera_from_hand, const Eigen::Vector3d& ray_in_camera,
                  const HandModel& hand);

// The calibration of a frame's camera (a mono sensor's, or a stereo sensor's left camera).
const camera::PinholeCamera& CameraOf(const dataset::Dataset& data, const dataset::Frame& frame);

// Every frame of the dataset's mono or stereo-left camera sensors, in order; each frame paired
// with the next frame of the same sensor and grasp (the last with the one before). A frame that
// cannot be read is a kFailed record with the reason.
std::vector<Detection> DetectAll(const dataset::Dataset& dataset, const DetectorOptions& options);

}  // namespace toolframe::motion_tip
