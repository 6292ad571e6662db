// Point clouds of rgbd frames: a PCD file, or a depth PNG with the sensor's intrinsics. Plain Eigen
// storage, so this header (and its users) need no PCL; articulation converts to PCL where it must.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "toolframe/dataset/dataset.h"

namespace toolframe::dataset {

struct OrganizedCloud {
  int width = 0;
  int height = 0;  // 1 for an unorganized cloud
  std::vector<Eigen::Vector3f>
      points_in_camera;  // row-major, width*height, metres; NaN = no return
  std::vector<std::array<std::uint8_t, 3>>
      rgb;  // same size, or empty when the source has no colour
  bool organized() const { return height > 1; }
  std::size_t valid_points() const;  // points with finite coordinates
};

// The header of a PCD file (PCL's format, versions 0.5-0.7), parsed and checked before PCL touches
// the data: PCL's own reader crashes on malformed headers, so it only ever sees files this accepts.
struct PcdHeader {
  std::vector<std::string> fields;
  std::vector<int> sizes;
  std::vector<char> types;  // 'F', 'I', 'U'
  std::vector<int> counts;
  int width = 0, height = 0;
  std::int64_t points = 0;
  std::string data;             // "ascii", "binary" or "binary_compressed"
  std::size_t data_offset = 0;  // byte offset of the data section
  std::size_t point_step() const;
  int FieldIndex(std::string_view name) const;  // -1 when absent
};

// Largest PCD file accepted: 1 GiB; largest point count: 100 million.
inline constexpr std::uintmax_t kMaxPcdBytes = 1ull << 30;
inline constexpr std::int64_t kMaxPcdPoints = 100'000'000;

// Parses the header in `file_bytes` and checks it against the file: known keywords, consistent
// field counts, WIDTH*HEIGHT = POINTS, float x, y, z fields, and a data section as large as the
// header says (binary: points * point step; binary_compressed: the sizes in its 8-byte prefix).
// Throws InputError(`file`, "line N" or "DATA", reason).
PcdHeader ParsePcdHeader(std::string_view file_bytes, const std::string& file);

// Reads a PCD file (header checked as above, data decoded by PCL). InputError on any problem.
OrganizedCloud ReadPcd(const std::filesystem::path& path);

// The cloud of an rgbd frame: its "cloud" PCD, or else its "depth" PNG back-projected through the
// sensor's intrinsics (camera frame: x right, y down, z forward). Throws InputError naming the
// manifest pointer and the file. The cloud's size must match the sensor's intrinsics.
OrganizedCloud LoadCloud(const Dataset& dataset, const Frame& frame);

}  // namespace toolframe::dataset
