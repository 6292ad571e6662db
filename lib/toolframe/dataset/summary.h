// What `toolframe dataset info` prints: a summary of a dataset from its manifest and calibrations
// (no image is decoded).
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>

#include "toolframe/dataset/dataset.h"

namespace toolframe::dataset {

// Keys: name, description, frames, grasps, duration_s, tool, sensors (per sensor: type, frames,
// image size, rectified, baseline_m, ...), frames_with (counts of optional per-frame data), truth.
nlohmann::json SummarizeDataset(const Dataset& dataset);

// The same summary as aligned human-readable text, one fact per line.
std::string FormatSummary(const nlohmann::json& summary);

}  // namespace toolframe::dataset
