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
};

struct MotionOptions {
  // "block": exhaustive block matching against the next frame's edge pixels (paper 2's method);
  // "lk": pyramidal Lucas-Kanade at the edge pixels, covariance from the window's structure tensor
  // (docs/motion-tip.md compares the two).
  std::string method = "block";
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
  double min_radius_px = 3.0;  // smallest scale (circle radius), px
  int scales = 9;              // radii min_radius * sqrt(2)^s
  double min_response = 1.0;   // candidates weaker than this are dropped (normalised units)
  double weight_power = 1.0;   // each vote carries (weight - 2)^power
};

struct DetectorOptions {
  EdgeOptions edges;
  MotionOptions motion;
  InterestOptions interest;
  int robot_candidates = 1;           // per frame with a hand pose (the strongest)
  int demonstration_candidates = 10;  // per demonstration frame (paper 2, sec. IV)
  int threads = 0;                    // workers over frames; 0: hardware concurrency
  std::string debug_dir;              // non-empty: each frame's motion-weighted edge map (PNG)
  std::string Problem() const;        // "--flag: reason" or ""
};

struct Candidate {
  Eigen::Vector2d px = Eigen::Vector2d::Zero();  // in the image as recorded
  double scale_px = 0.0;                         // the circle's radius
  double response = 0.0;                         // normalised votes (docs/motion-tip.md)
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
  std::vector<Candidate> candidates;  // strongest first
  int edges = 0;                      // edge pixels matched
  int moving_edges = 0;               // of those, outside the global model (weight > 3)
  // The global affine motion, px per frame: v = A (u, v, 1)^T, row-major 2x3.
  std::vector<double> global_affine;
  StageTimesMs times;
};

// Every frame of the dataset's mono or stereo-left camera sensors, in order; each frame paired
// with the next frame of the same sensor and grasp (the last with the one before). A frame that
// cannot be read is a kFailed record with the reason.
std::vector<Detection> DetectAll(const dataset::Dataset& dataset, const DetectorOptions& options);

}  // namespace toolframe::motion_tip
