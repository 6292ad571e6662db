// `toolframe eval flap`: the flap tracker's records and tool file against truth.json's hinge
// (docs/flap.md, "Evaluation").
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "toolframe/articulation/flap.h"
#include "toolframe/core/numbers.h"
#include "toolframe/dataset/dataset.h"
#include "toolframe/dataset/truth.h"

namespace toolframe::articulation {

struct FlapEvalOptions {
  // Axis, point and L1/L2 figures count frames where the flap has turned at least this far from
  // its angle in the grasp's first frame (the "once the flap has turned 15 degrees").
  double turned_deg = 15.0;
  double axis_tolerance_deg = 1.0;  // the targets, for the pass fractions
  double point_tolerance_mm = 5.0;
};

// The grasp's final estimate, as tool.json gives it (hand frame).
struct FinalEstimate {
  std::string grasp;
  bool usable = false;
  Eigen::Vector3d axis_in_hand = Eigen::Vector3d::UnitY();
  Eigen::Vector3d point_in_hand_m = Eigen::Vector3d::Zero();
};

struct GraspFlapEval {
  std::string grasp;
  int frames = 0, frames_turned = 0, frames_axis_valid = 0;
  // Causal estimates over the frames turned >= turned_deg (a frame without an estimate counts as
  // a miss in the pass fractions).
  Stats axis_error_deg, point_error_mm, foot_error_mm, effector_distance_error_mm;
  double axis_within_tolerance = 0, point_within_tolerance = 0;  // fractions of turned frames
  // The turn (degrees from the first frame) from which on every frame's causal estimate is within
  // tolerance (axis direction; axis point); nullopt when the last frame's is not.
  std::optional<double> axis_converged_deg, point_converged_deg;
  double theta_rms_deg = 0, theta_rms_invisible_deg = 0, theta_max_error_deg = 0;
  double theta_causal_rms_deg = 0;  // the causal filter's angles (records' theta_causal_rad)
  int frames_invisible = 0;
  // The final estimate (tool.json), if given.
  bool has_final = false, final_usable = false;
  double final_axis_error_deg = 0, final_point_error_mm = 0;
};

struct FlapEvalReport {
  std::vector<GraspFlapEval> grasps;
  // Over all grasps' frames.
  Stats axis_error_deg, point_error_mm, foot_error_mm;
  double axis_within_tolerance = 0, point_within_tolerance = 0;
  double theta_rms_deg = 0, theta_rms_invisible_deg = 0, theta_causal_rms_deg = 0;
  Stats final_axis_error_deg, final_point_error_mm, grasp_theta_rms_deg;
  Stats axis_converged_deg, point_converged_deg;  // over the grasps that converged
  int grasps_axis_converged = 0, grasps_point_converged = 0;
  int grasps_usable = 0;
};

// Throws InputError when a record names a frame the manifest or the truth lacks, or the truth
// has no hinge for it.
FlapEvalReport EvaluateFlap(const dataset::Dataset& dataset, const dataset::Truth& truth,
                            const std::vector<FrameRecord>& records,
                            const std::vector<FinalEstimate>& finals,
                            const FlapEvalOptions& options);

nlohmann::ordered_json FlapReportToJson(const FlapEvalReport& report,
                                        const FlapEvalOptions& options);

}  // namespace toolframe::articulation
