// flap.jsonl of `toolframe flap`: one JSON object per rgbd frame (docs/flap.md, "Output"), read
// back by `toolframe eval flap`.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "toolframe/articulation/flap.h"

namespace toolframe::articulation {

inline constexpr const char* kFlapRecordFormat = "toolframe.flap-frame/1";

nlohmann::ordered_json FrameRecordToJson(const FrameRecord& record);
// Throws InputError(file, "line N: pointer", reason) for a malformed record. Reads what the
// evaluation needs (ids, status, the causal axis, theta, L1, L2, visibility); the planes and the
// histogram are not read back.
FrameRecord FrameRecordFromJson(const nlohmann::json& record, const std::string& file,
                                std::size_t line);

void WriteFrameRecords(const std::filesystem::path& path, const std::vector<FrameRecord>& records);
std::vector<FrameRecord> ReadFrameRecords(const std::filesystem::path& path);

}  // namespace toolframe::articulation
