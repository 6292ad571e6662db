#include "toolframe/cli/command_util.h"

#include <filesystem>

#include "toolframe/core/error.h"

namespace toolframe::cli {

std::optional<dataset::Dataset> OpenDatasetAndOutput(const std::string& dataset_dir,
                                                     const std::string& out_dir,
                                                     std::ostream& err) {
  std::optional<dataset::Dataset> data;
  try {
    data = dataset::Dataset::Open(dataset_dir);
  } catch (const InputError& e) {
    err << "error: " << e.what() << "\n";
    return std::nullopt;
  }
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) {
    err << "error: " << out_dir << ": cannot create the output folder: " << ec.message() << "\n";
    return std::nullopt;
  }
  return data;
}

}  // namespace toolframe::cli
