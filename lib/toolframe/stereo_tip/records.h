// detections.jsonl: one JSON object per frame (docs/stereo-tip.md, "Output"), written by
// `toolframe stereo-tip` and read back by `toolframe eval stereo-tip` and `eval roc`.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "toolframe/stereo_tip/detector.h"

namespace toolframe::stereo_tip {

inline constexpr const char* kDetectionsFormat = "toolframe.stereo-tip-detection/1";

nlohmann::ordered_json DetectionToJson(const Detection& detection);
// Throws InputError(file, "line N: pointer", reason) for a malformed record.
Detection DetectionFromJson(const nlohmann::json& record, const std::string& file,
                            std::size_t line);

// Writes one line per detection, atomically (temporary file, then rename).
void WriteDetections(const std::filesystem::path& path, const std::vector<Detection>& detections);
std::vector<Detection> ReadDetections(const std::filesystem::path& path);

}  // namespace toolframe::stereo_tip
