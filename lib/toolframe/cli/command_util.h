// Pieces the batch commands share (internal to the cli module).
#pragma once

#include <optional>
#include <ostream>
#include <string>

#include "toolframe/dataset/dataset.h"

namespace toolframe::cli {

// Opens the dataset and creates the output folder. On a problem prints one "error: ..." line to
// `err` and returns nullopt (the command then exits with kExitBadInput).
std::optional<dataset::Dataset> OpenDatasetAndOutput(const std::string& dataset_dir,
                                                     const std::string& out_dir, std::ostream& err);

}  // namespace toolframe::cli
