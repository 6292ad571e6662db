// detections.jsonl of `toolframe motion-tip`: one JSON object per frame (docs/motion-tip.md,
// "Output"), read back by `toolframe eval motion-tip`.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "toolframe/motion_tip/detector.h"

namespace toolframe::motion_tip {

inline constexpr const char* kDetectionsFormat = "toolframe.motion-tip-detection/1";

nlohmann::ordered_json DetectionToJson(const Detection& detection);
// Throws InputError(file, "line N: pointer", reason) for a malformed record.
Detection DetectionFromJson(const nlohmann::json& record, const std::string& file,
                            std::size_t line);

// One line per detection, atomically (temporary file, then rename).
void WriteDetections(const std::filesystem::path& path, const std::vector<Detection>& detections);
std::vector<Detection> ReadDetections(const std::filesystem::path& path);

}  // namespace toolframe::motion_tip
