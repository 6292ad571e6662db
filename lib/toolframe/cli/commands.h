// Command handlers: options struct -> library call -> outputs. Each returns an ExitCode (app.h) and
// writes results to `out`, diagnostics (one line each) to `err`. Bad input is reported, never
// thrown.
#pragma once

#include <ostream>
#include <string>

namespace toolframe::cli {

struct DatasetValidateOptions {
  std::string dataset_dir;  // folder holding dataset.json
  bool decode = true;       // decode every image and cloud, not just check that it exists
  int threads = 0;          // 0 = hardware concurrency
  bool json = false;        // print the report as JSON on `out`
  bool progress = true;     // progress bar on a terminal
};
int RunDatasetValidate(const DatasetValidateOptions& options, std::ostream& out, std::ostream& err);

struct DatasetInfoOptions {
  std::string dataset_dir;
  bool json = false;
};
int RunDatasetInfo(const DatasetInfoOptions& options, std::ostream& out, std::ostream& err);

struct ToolValidateOptions {
  std::string tool_file;
  bool json = false;  // print the parsed tool(s) as normalised tool-file JSON
};
// `tool validate` and `tool show`: reads and checks a tool file; prints a summary (or the
// normalised file with --json).
int RunToolValidate(const ToolValidateOptions& options, std::ostream& out, std::ostream& err);

}  // namespace toolframe::cli
