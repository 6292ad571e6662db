#include "toolframe/cli/eval_command.h"

#include <filesystem>
#include <iomanip>
#include <sstream>

#include "toolframe/cli/app.h"
#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"
#include "toolframe/dataset/dataset.h"
#include "toolframe/dataset/truth.h"
#include "toolframe/stereo_tip/eval.h"
#include "toolframe/stereo_tip/records.h"
#include "toolframe/tool/tool_file.h"

namespace toolframe::cli {
namespace {

namespace fs = std::filesystem;

struct Inputs {
  dataset::Truth truth;
  std::vector<stereo_tip::Detection> detections;
  std::vector<std::pair<std::string, std::optional<Rigid3>>> tools;
};

Inputs Read(const EvalCommandOptions& o) {
  Inputs in;
  const dataset::Dataset data = dataset::Dataset::Open(o.dataset_dir);
  if (!data.has_truth())
    throw InputError(data.truth_path().string(), "", "no truth.json: nothing to evaluate against");
  in.truth = dataset::ReadTruth(data.truth_path());
  dataset::CheckTruthAgainst(in.truth, data.manifest(), data.truth_path().string());
  in.detections = stereo_tip::ReadDetections(o.detections_file);
  for (const stereo_tip::Detection& d : in.detections) {
    if (!in.truth.FindFrame(d.frame_id)) {
      throw InputError(o.detections_file, "frame \"" + d.frame_id + "\"",
                       "not a frame of the dataset's truth.json (detections of another dataset?)");
    }
  }
  if (!o.tool_file.empty()) {
    const tool::ToolFile file = tool::ReadToolFile(o.tool_file);
    for (const tool::ToolFrame& t : file.tools) {
      in.tools.emplace_back(t.grasp.value_or(""), t.quality.usable
                                                      ? std::optional<Rigid3>(t.parent_from_child)
                                                      : std::nullopt);
    }
  }
  return in;
}

stereo_tip::EvalOptions Options(const EvalCommandOptions& o) {
  stereo_tip::EvalOptions e;
  e.position_tolerance_m = o.position_tolerance_mm / 1000.0;
  e.axis_tolerance_deg = o.axis_tolerance_deg;
  return e;
}

}  // namespace

int RunEvalStereoTip(const EvalCommandOptions& o, std::ostream& out, std::ostream& err) {
  if (!(o.position_tolerance_mm > 0 && o.axis_tolerance_deg > 0)) {
    err << "error: --position-tolerance-mm and --axis-tolerance-deg must be > 0\n";
    return kExitBadInput;
  }
  try {
    const Inputs in = Read(o);
    const stereo_tip::EvalOptions eo = Options(o);
    const stereo_tip::EvalReport r = stereo_tip::Evaluate(in.truth, in.detections, eo, in.tools);
    const nlohmann::ordered_json j = stereo_tip::ReportToJson(r, eo);
    if (!o.out_dir.empty()) {
      fs::create_directories(o.out_dir);
      WriteFileAtomic(fs::path(o.out_dir) / "eval.json", j.dump(2) + "\n");
    }
    if (o.json) {
      out << j.dump(2) << "\n";
      return kExitOk;
    }
    out << std::fixed << std::setprecision(1);
    out << "frames: " << r.visible << " with a visible tip, " << r.not_visible << " without\n";
    for (const auto& [name, n] : r.counts) out << "  " << name << ": " << n << "\n";
    out << "success rate " << 100 * r.success_rate << " %, false positives "
        << r.counts.at("false positive") << " of " << r.not_visible << " (tolerances "
        << o.position_tolerance_mm << " mm, " << o.axis_tolerance_deg << " deg)\n";
    out << std::setprecision(2) << "tip error (found, visible; n=" << r.tip_error_mm.n
        << "): median " << r.tip_error_mm.median << " mm, mean " << r.tip_error_mm.mean << " +- "
        << r.tip_error_mm.std << ", p95 " << r.tip_error_mm.p95 << "\n";
    out << "axis error: median " << r.axis_error_deg.median << " deg, mean "
        << r.axis_error_deg.mean << " +- " << r.axis_error_deg.std << ", p95 "
        << r.axis_error_deg.p95 << "\n";
    if (!r.grasps.empty()) {
      out << "fused hand_from_tip (" << r.grasp_tip_error_mm.n
          << " usable grasps): tip error median " << r.grasp_tip_error_mm.median << " mm (max "
          << r.grasp_tip_error_mm.max << "), axis median " << r.grasp_axis_error_deg.median
          << " deg (max " << r.grasp_axis_error_deg.max << ")\n";
    }
    return kExitOk;
  } catch (const InputError& e) {
    err << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
}

int RunEvalRoc(const EvalCommandOptions& o, std::ostream& out, std::ostream& err) {
  if (o.out_dir.empty()) {
    err << "error: --out DIR is required\n";
    return kExitBadInput;
  }
  if (!(o.roc_step > 0 && o.roc_to >= o.roc_from && o.roc_from > 0)) {
    err << "error: --from, --to, --step: need 0 < from <= to and step > 0\n";
    return kExitBadInput;
  }
  try {
    const Inputs in = Read(o);
    const std::vector<stereo_tip::RocRow> rows =
        stereo_tip::RocSweep(in.truth, in.detections, Options(o), o.roc_from, o.roc_to, o.roc_step);
    std::ostringstream csv;
    csv << "threshold,success_rate,false_positive_rate,success,not_found,wrong_position,wrong_"
           "orientation,false_positives\n";
    nlohmann::ordered_json j = nlohmann::ordered_json::array();
    for (const stereo_tip::RocRow& r : rows) {
      csv << r.threshold << "," << r.success_rate << "," << r.false_positive_rate << ","
          << r.success << "," << r.not_found << "," << r.wrong_position << ","
          << r.wrong_orientation << "," << r.false_positives << "\n";
      j.push_back({{"threshold", r.threshold},
                   {"success_rate", r.success_rate},
                   {"false_positive_rate", r.false_positive_rate},
                   {"success", r.success},
                   {"not_found", r.not_found},
                   {"wrong_position", r.wrong_position},
                   {"wrong_orientation", r.wrong_orientation},
                   {"false_positives", r.false_positives}});
    }
    fs::create_directories(o.out_dir);
    WriteFileAtomic(fs::path(o.out_dir) / "roc.csv", csv.str());
    WriteFileAtomic(fs::path(o.out_dir) / "roc.json", j.dump(2) + "\n");
    out << csv.str();
    return kExitOk;
  } catch (const InputError& e) {
    err << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
}

}  // namespace toolframe::cli
