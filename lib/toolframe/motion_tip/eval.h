// Evaluation of motion-tip detections and tip estimates against truth.json (docs/motion-tip.md,
// "Evaluation"). Reads truth, so it lives apart from the detector.
#pragma once

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "toolframe/core/numbers.h"  // Stats
#include "toolframe/core/rigid3.h"
#include "toolframe/dataset/truth.h"
#include "toolframe/motion_tip/detector.h"

namespace toolframe::motion_tip {

struct EvalOptions {
  double min_tolerance_px = 5.0;  // a detection within max(this, the tip's image radius) is a hit
  // The tip's image radius: sqrt(n / pi) for the n tip-part pixels (label 2) of the frame's label
  // image within this of the true tip pixel; without a label image, min_tolerance_px.
  double radius_window_px = 20.0;
};

struct FrameEval {
  std::string frame_id, grasp;
  bool demonstration = false, visible = false, found = false;
  // With several working ends (truth's other_tips: a hammer's face and peen) every visible end is
  // a target; the strongest candidate is scored against the nearest (by error over tolerance).
  double error_px = 0;       // strongest candidate to the nearest visible tip (found and visible)
  double tolerance_px = 0;   // max(min_tolerance_px, that tip's radius)
  int tip_index = 0;         // which: 0 the frame's tip, k the k-th of other_tips
  bool hit = false;          // strongest candidate within tolerance of a visible tip
  bool hit_any = false;      // any candidate within tolerance of a visible tip
  bool hit_primary = false;  // strongest candidate within tolerance of the frame's tip itself
};

struct GraspEval {
  std::string grasp;
  bool usable = false;
  std::string reason;
  double tip_error_mm = 0;  // to the nearest of the grasp's tips
  int tip_index = 0;        // which: 0 hand_from_tip's origin, k the k-th of other_tips_in_hand
};

struct EvalReport {
  std::vector<FrameEval> frames;
  int robot_visible = 0, robot_hits = 0, demo_visible = 0, demo_hits = 0, demo_hits_any = 0;
  int robot_hits_primary = 0;  // robot frames hit on the frame's tip itself (not another end)
  int not_visible = 0, failed = 0;
  Stats robot_error_px, demo_error_px;  // of the strongest candidate, visible frames where found
  std::vector<GraspEval> grasps;
  Stats grasp_error_mm;
};

// `dataset_dir` resolves the truth's label files. `tools`: per grasp id, the estimated tip in the
// hand frame (nullopt: not usable, with the reason).
struct ToolEstimate {
  std::string grasp;
  std::optional<Eigen::Vector3d> tip_in_hand_m;
  std::string reason;
};
EvalReport Evaluate(const dataset::Truth& truth, const std::filesystem::path& dataset_dir,
                    const std::vector<Detection>& detections, const EvalOptions& options,
                    const std::vector<ToolEstimate>& tools = {});

nlohmann::ordered_json ReportToJson(const EvalReport& report, const EvalOptions& options);

// The true tip pixel of a frame (role "image", else "left") and the hit tolerance there:
// max(min_tolerance_px, the tip's image radius from the label image). false when the tip is not
// visible.
bool TipAndTolerance(const dataset::TruthFrame& truth, const std::filesystem::path& dataset_dir,
                     const EvalOptions& options, Eigen::Vector2d* tip_px, double* tolerance_px);
// Every visible working end of a frame: its tip (index 0) and the visible ones of other_tips
// (index k), each with its pixel and tolerance (the radius from the same label image: the tip
// part holds every end's triangles). Empty when none is visible.
struct TipTarget {
  Eigen::Vector2d px = Eigen::Vector2d::Zero();
  double tolerance_px = 0;
  int index = 0;
};
std::vector<TipTarget> VisibleTips(const dataset::TruthFrame& truth,
                                   const std::filesystem::path& dataset_dir,
                                   const EvalOptions& options);

// Tracked pixels (tracks.jsonl of `motion-tip --track`) against the truth: frames with a visible
// tip, those tracked within the tolerance, the median error.
struct TrackEval {
  int visible = 0, hits = 0;
  Stats error_px;
};
TrackEval EvaluateTracks(const dataset::Truth& truth, const std::filesystem::path& dataset_dir,
                         const std::vector<std::pair<std::string, Eigen::Vector2d>>& tracked,
                         const EvalOptions& options);

}  // namespace toolframe::motion_tip
