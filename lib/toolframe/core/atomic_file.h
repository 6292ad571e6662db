// Atomic file output: every file toolframe writes appears complete or not at all.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace toolframe {

// Writes `contents` to a temporary file in the same directory as `path`, flushes it to disk, then
// renames it over `path` (atomic on POSIX within one file system). On any failure the temporary is
// removed, `path` is untouched, and InputError names `path` and the reason. Creates no directories.
void WriteFileAtomic(const std::filesystem::path& path, std::string_view contents);

// Reads a whole file. InputError (file, reason) when it is missing, unreadable, not a regular file,
// or larger than `max_bytes` (checked before reading, so a huge file costs nothing).
std::string ReadFileLimited(const std::filesystem::path& path, std::uintmax_t max_bytes);

}  // namespace toolframe
