#include <nlohmann/json.hpp>

#include "toolframe/cli/app.h"
#include "toolframe/cli/commands.h"
#include "toolframe/core/error.h"
#include "toolframe/dataset/dataset.h"
#include "toolframe/dataset/summary.h"
#include "toolframe/dataset/validate.h"

namespace toolframe::cli {

int RunDatasetValidate(const DatasetValidateOptions& options, std::ostream& out,
                       std::ostream& err) {
  dataset::ValidateOptions validate;
  validate.decode_files = options.decode;
  validate.threads = options.threads;
  validate.progress = options.progress;
  std::string why;
  if (!validate.Validate(&why)) {
    err << "error: --" << why << "\n";
    return kExitBadInput;
  }
  const dataset::ValidationReport report = dataset::ValidateDataset(options.dataset_dir, validate);
  if (options.json) {
    nlohmann::ordered_json j;
    j["dataset"] = options.dataset_dir;
    j["valid"] = report.ok();
    j["frames"] = report.frames;
    j["files_checked"] = report.files_checked;
    j["decoded"] = options.decode;
    j["truth_checked"] = report.truth_checked;
    j["problems"] = nlohmann::ordered_json::array();
    for (const dataset::Problem& p : report.problems) {
      j["problems"].push_back({{"file", p.file}, {"pointer", p.pointer}, {"reason", p.reason}});
    }
    out << j.dump(2) << "\n";
  }
  for (const dataset::Problem& p : report.problems) err << "error: " << p.ToString() << "\n";
  if (!report.ok()) return kExitBadInput;
  if (!options.json) {
    out << "valid: " << options.dataset_dir << ": " << report.frames << " frames, "
        << report.files_checked << " files " << (options.decode ? "decoded" : "present")
        << (report.truth_checked ? ", truth.json consistent" : "") << "\n";
  }
  return kExitOk;
}

int RunDatasetInfo(const DatasetInfoOptions& options, std::ostream& out, std::ostream& err) {
  try {
    const dataset::Dataset dataset = dataset::Dataset::Open(options.dataset_dir);
    const nlohmann::json summary = dataset::SummarizeDataset(dataset);
    if (options.json) {
      out << summary.dump(2) << "\n";
    } else {
      out << dataset::FormatSummary(summary);
    }
    return kExitOk;
  } catch (const InputError& e) {
    err << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
}

}  // namespace toolframe::cli
