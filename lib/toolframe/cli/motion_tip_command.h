// `toolframe motion-tip --dataset D --out O`: paper 2's edge-motion tip detector over a recorded
// mono video, and per robot grasp the maximum-likelihood tip in the hand frame; writes
// O/detections.jsonl and O/tool.json (docs/motion-tip.md). `toolframe eval motion-tip` scores them.
#pragma once

#include <optional>
#include <ostream>
#include <string>

#include "toolframe/motion_tip/detector.h"
#include "toolframe/tip_estimation/estimator.h"

namespace toolframe::cli {

struct MotionTipCommandOptions {
  std::string dataset_dir;
  std::string out_dir;
  bool json = false;
  std::string name;  // the tool's name in tool.json; "" = the dataset's tool name, else "tool"
  motion_tip::DetectorOptions detector;
  std::optional<double> sigma_t_px, sigma_f_px, mixing;  // unset: EM / the image
  // EM's ceiling on sigma_t; reaching it refuses the grasp (tip_estimation::EstimateOptions).
  double max_sigma_t_px = tip_estimation::EstimateOptions{}.max_sigma_t_px;
  double prior_radius_m = 1.0;
  double min_rotation_spread_deg = 10.0;
  int min_observations = 6;
  bool nelder_mead = false;  // the reference solver instead of Ceres
  bool em_sigma_f = false;   // estimate sigma_f by EM too (tip_estimation::EstimateOptions)
  // The farther of two consistent points when the detections the estimate calls false agree on
  // one farther from the hand (tip_estimation::EstimateDistalTip); false: the paper's estimate.
  bool distal_cluster = true;
  // Non-empty: estimate from these detections (a detections.jsonl of this dataset) instead of
  // detecting again; --out then gets tool.json only.
  std::string detections_file;
  // Build the visual model of each usable grasp's tip and track it through the grasp's frames
  // (paper 2, sec. V-VI): O/tracks.jsonl.
  bool track = false;
};

// Exit codes: kExitOk when at least one grasp has a usable tip (or the dataset has only
// demonstrations); kExitBadInput for bad options or an unreadable dataset; kExitFailed otherwise.
int RunMotionTip(const MotionTipCommandOptions& options, std::ostream& out, std::ostream& err);

struct EvalMotionTipOptions {
  std::string dataset_dir;
  std::string detections_file;
  std::string tool_file;    // optional
  std::string tracks_file;  // optional: tracks.jsonl of `motion-tip --track`
  std::string out_dir;      // optional: eval.json
  double min_tolerance_px = 5.0;
  bool json = false;
};
int RunEvalMotionTip(const EvalMotionTipOptions& options, std::ostream& out, std::ostream& err);

}  // namespace toolframe::cli
