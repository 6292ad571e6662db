// `toolframe eval stereo-tip` and `toolframe eval roc`: detections against truth.json
// (docs/stereo-tip.md, "Evaluation").
#pragma once

#include <ostream>
#include <string>

namespace toolframe::cli {

struct EvalCommandOptions {
  std::string dataset_dir;
  std::string detections_file;
  std::string tool_file;  // optional: the fused tool.json, compared per grasp
  std::string out_dir;    // optional for stereo-tip (eval.json), required for roc
  double position_tolerance_mm = 10.0;
  double axis_tolerance_deg = 10.0;
  double roc_from = 1.2, roc_to = 3.0, roc_step = 0.1;
  bool json = false;
};

int RunEvalStereoTip(const EvalCommandOptions& options, std::ostream& out, std::ostream& err);
// Writes OUT/roc.csv and OUT/roc.json.
int RunEvalRoc(const EvalCommandOptions& options, std::ostream& out, std::ostream& err);

}  // namespace toolframe::cli
