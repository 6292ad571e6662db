// JSON Lines files of records (detections.jsonl and the like): one record per line, written
// atomically, read back with the file and line in every error.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "toolframe/core/atomic_file.h"
#include "toolframe/core/json.h"

namespace toolframe {

// to_json(record) -> JSON value; one line each; temporary file, then rename.
template <typename T, typename ToJson>
void WriteJsonLines(const std::filesystem::path& path, const std::vector<T>& records,
                    ToJson to_json) {
  std::string text;
  for (const T& r : records) text += to_json(r).dump() + "\n";
  WriteFileAtomic(path, text);
}

// from_json(value, file, line) -> T for every non-blank line (ForEachJsonLine's errors).
template <typename T, typename FromJson>
std::vector<T> ReadJsonLines(const std::filesystem::path& path, FromJson from_json) {
  std::vector<T> out;
  ForEachJsonLine(path, [&](const nlohmann::json& j, std::size_t line) {
    out.push_back(from_json(j, path.string(), line));
  });
  return out;
}

}  // namespace toolframe
