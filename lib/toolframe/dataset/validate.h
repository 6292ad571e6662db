// Full validation of a recorded dataset (`toolframe dataset validate`): everything Dataset::Open
// checks, plus every frame's files decoded and checked against the calibration, plus truth.json if
// present.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace toolframe::dataset {

struct Problem {
  std::string file;     // the file at fault (the manifest for a bad reference to a frame file)
  std::string pointer;  // JSON pointer or other locator; may be empty
  std::string reason;
  std::string ToString() const;  // "FILE: POINTER: REASON", one line
};

struct ValidateOptions {
  bool decode_files = true;  // decode every image / cloud (false: check existence only)
  int threads = 0;           // worker threads for decoding; 0 = hardware concurrency
  bool progress = true;      // progress bar on a terminal (stderr)
  bool Validate(std::string* why) const;
};

struct ValidationReport {
  std::vector<Problem> problems;  // empty: the dataset is valid
  std::size_t frames = 0;         // frames in the manifest (0 when it could not be parsed)
  std::size_t files_checked = 0;
  bool truth_checked = false;
  bool ok() const { return problems.empty(); }
};

// Never throws for bad input: every problem becomes a Problem. Structural problems of the manifest
// stop the validation at the first one (later checks would only repeat it); problems with frame
// files are all collected, in frame order.
ValidationReport ValidateDataset(const std::filesystem::path& dir, const ValidateOptions& options);

}  // namespace toolframe::dataset
