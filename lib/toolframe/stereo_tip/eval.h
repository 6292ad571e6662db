// Evaluation of stereo-tip detections against truth.json (docs/stereo-tip.md, "Evaluation"):
// paper 1's outcome classes, error statistics, the fused tool's error, and the ROC sweep of the
// aspect-ratio threshold. Reads truth, so it lives apart from the detector.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "toolframe/dataset/truth.h"
#include "toolframe/stereo_tip/detector.h"

namespace toolframe::stereo_tip {

struct EvalOptions {
  double position_tolerance_m =
      0.01;                          // a found tip farther than this from the truth: wrong position
  double axis_tolerance_deg = 10.0;  // an axis farther than this: wrong orientation
  // Re-decide "found" at this aspect threshold (has 3D, checks passed, aspect >= it); nullopt:
  // the detector's own status.
  std::optional<double> aspect_threshold;
};

// kHiddenTipFound: a frame whose tip the truth marks as not visible only because it is hidden by
// chance (by the hand, the target or clutter, in either view; no designed negative), found
// within the position tolerance of the real tip: the bit was detected, so it is no false
// positive, but it is not counted as a success either.
enum class Outcome {
  kSuccess,
  kNotFound,
  kWrongPosition,
  kWrongOrientation,
  kFalsePositive,
  kTrueNegative,
  kHiddenTipFound
};
const char* OutcomeName(Outcome outcome);  // "success", "not found", ...

struct FrameEval {
  std::string frame_id, grasp;
  Outcome outcome = Outcome::kNotFound;
  bool visible = false, found = false;
  double tip_error_m = 0.0, axis_error_deg = 0.0;               // when found and visible
  Eigen::Vector3d tip_error_in_hand = Eigen::Vector3d::Zero();  // found - truth, hand frame
};

struct ErrorStats {
  int n = 0;
  double mean = 0, median = 0, std = 0, p95 = 0, max = 0;
};
ErrorStats Stats(std::vector<double> values);

struct GraspEval {
  std::string grasp;
  bool usable = false;
  double tip_error_m = 0.0, axis_error_deg = 0.0;
};

struct EvalReport {
  std::vector<FrameEval> frames;
  std::map<std::string, int> counts;  // by OutcomeName
  int visible = 0, not_visible = 0;
  double success_rate = 0.0;                // success / visible
  double false_positive_rate = 0.0;         // false positives / not visible (0 when none)
  ErrorStats tip_error_mm, axis_error_deg;  // over found frames with a visible tip (all of them)
  ErrorStats tip_error_mm_success, axis_error_deg_success;        // over successes only
  Eigen::Vector3d tip_bias_in_hand_mm = Eigen::Vector3d::Zero();  // mean error per hand axis
  std::vector<GraspEval> grasps;                                  // when a tool file was given
  ErrorStats grasp_tip_error_mm, grasp_axis_error_deg;
};

// Frames without a truth record are skipped. `tools` (optional): the tool file's tools, one per
// grasp, compared with truth's hand_from_tip (position and z axis; the roll is not measured).
EvalReport Evaluate(const dataset::Truth& truth, const std::vector<Detection>& detections,
                    const EvalOptions& options,
                    const std::vector<std::pair<std::string, std::optional<Rigid3>>>& tools = {});

nlohmann::ordered_json ReportToJson(const EvalReport& report, const EvalOptions& options);

struct RocRow {
  double threshold = 0.0;
  double success_rate = 0.0, false_positive_rate = 0.0;
  int success = 0, not_found = 0, wrong_position = 0, wrong_orientation = 0, false_positives = 0;
};
// One row per threshold from `from` to `to` in `step`s.
std::vector<RocRow> RocSweep(const dataset::Truth& truth, const std::vector<Detection>& detections,
                             EvalOptions options, double from, double to, double step);

}  // namespace toolframe::stereo_tip
