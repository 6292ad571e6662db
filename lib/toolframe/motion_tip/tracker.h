// Paper 2's visual model of the tip and its tracker (sec. V-VI): patches normalised to the tip's
// scale and rotated to the projected hand-to-tip direction, a Gaussian model of their descriptors,
// and a tracker that searches around the kinematically predicted tip. OpenCV-free interface.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "toolframe/camera/pinhole.h"
#include "toolframe/core/rigid3.h"
#include "toolframe/motion_tip/detector.h"

namespace toolframe::motion_tip {

struct TrackerOptions {
  int patch_px = 16;                    // the normalised patch's side
  double patch_scales = 4.0;            // the patch spans this many tip radii
  double model_radius_px = 10.0;        // a detection this near the prediction places a model patch
  double search_radius_px = 30.0;       // around the prediction
  double step_px = 1.0;                 // search grid
  double prediction_sigma_px = 15.0;    // the prior on the distance to the prediction
  double extrapolation_sigma_px = 6.0;  // ... and to the extrapolated error vector
  double min_variance = 1e-4;           // floor of the descriptor model's per-element variance
};

// One frame the tracker sees: the grey image (row-major, width x height bytes) and the kinematics.
struct TrackFrame {
  std::string frame_id;
  int width = 0, height = 0;
  std::vector<unsigned char> grey;
  Rigid3 camera_from_hand;
};

struct TrackResult {
  std::string frame_id;
  bool tracked = false;  // false: the prediction is behind the camera or outside the image
  Eigen::Vector2d predicted_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d tracked_px = Eigen::Vector2d::Zero();
  double score = 0;  // the log-score of the best position
  // The visual re-estimate of the tip (sec. VI): the point on the tracked pixel's ray closest to
  // the current estimate, in the hand frame.
  Eigen::Vector3d tip_visual_in_hand_m = Eigen::Vector3d::Zero();
};

class TipTracker {
 public:
  // `tip_in_hand_m`: the estimate; `scale_px_at_1m`: the tip's image radius times its depth (the
  // detections' median), to predict the radius at any depth.
  TipTracker(camera::PinholeCamera camera, const Eigen::Vector3d& tip_in_hand_m,
             double scale_px_at_1m, TrackerOptions options = {});

  // Adds a model patch from a frame: at the detection when it lies within model_radius_px of the
  // prediction, else at the prediction. Returns false when the prediction is not in the image.
  bool AddModelFrame(const TrackFrame& frame, const Candidate* detection);
  int model_size() const { return static_cast<int>(patches_.size()); }

  // Builds the Gaussian model (mean, per-element variance). Precondition: model_size() >= 2.
  void FinishModel();

  // Tracks the next frame (in time order: the error vector is extrapolated from the previous two).
  TrackResult Track(const TrackFrame& frame);

 private:
  std::vector<float> Descriptor(const TrackFrame& frame, const Eigen::Vector2d& at, double angle,
                                double scale_px) const;
  bool Predict(const TrackFrame& frame, Eigen::Vector2d* px, double* angle, double* scale) const;

  camera::PinholeCamera camera_;
  Eigen::Vector3d tip_in_hand_m_;
  double scale_px_at_1m_;
  TrackerOptions options_;
  std::vector<std::vector<float>> patches_;
  std::vector<float> mean_, inverse_variance_;
  std::vector<Eigen::Vector2d> errors_;  // tracked - predicted, the last two frames
};

// A robot grasp end to end: the model from its found frames (the strongest candidate placing the
// patch when near the prediction), then every frame of it tracked in order. `detections`: the
// grasp's records in time order (frame_index set). The tip's radius at 1 m: the median over the
// found frames of scale x depth (8 mm when none is found). Frames whose image cannot be read are
// skipped with tracked = false. Empty when fewer than two model patches could be made.
std::vector<TrackResult> TrackGrasp(const dataset::Dataset& data,
                                    const std::vector<const Detection*>& detections,
                                    const Eigen::Vector3d& tip_in_hand_m,
                                    const TrackerOptions& options = {});

}  // namespace toolframe::motion_tip
