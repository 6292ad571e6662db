#include "toolframe/dataset/cloud.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"
#include "toolframe/dataset/images.h"

namespace toolframe::dataset {
namespace {

std::vector<std::string> Tokens(std::string_view line) {
  std::vector<std::string> out;
  std::istringstream in{std::string(line)};
  std::string token;
  while (in >> token) out.push_back(token);
  return out;
}

bool ParseInt(const std::string& text, std::int64_t* value) {
  if (text.empty() || text.size() > 18) return false;
  std::size_t i = 0;
  if (text[0] == '-') i = 1;
  if (i == text.size()) return false;
  for (std::size_t k = i; k < text.size(); ++k) {
    if (text[k] < '0' || text[k] > '9') return false;
  }
  *value = std::stoll(text);
  return true;
}

}  // namespace

std::size_t OrganizedCloud::valid_points() const {
  std::size_t n = 0;
  for (const Eigen::Vector3f& p : points_in_camera) n += p.allFinite() ? 1 : 0;
  return n;
}

std::size_t PcdHeader::point_step() const {
  std::size_t step = 0;
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    step += static_cast<std::size_t>(sizes[i]) * static_cast<std::size_t>(counts[i]);
  }
  return step;
}

int PcdHeader::FieldIndex(std::string_view name) const {
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (fields[i] == name) return static_cast<int>(i);
  }
  return -1;
}

PcdHeader ParsePcdHeader(std::string_view bytes, const std::string& file) {
  if (bytes.empty()) throw InputError(file, "", "PCD file is empty");
  PcdHeader header;
  bool have_width = false, have_height = false, have_points = false;
  std::size_t pos = 0;
  int line_number = 0;
  while (header.data.empty()) {
    if (pos >= bytes.size()) throw InputError(file, "", "PCD header ends before its DATA line");
    std::size_t end = bytes.find('\n', pos);
    if (end == std::string_view::npos) end = bytes.size();
    const std::string_view line = bytes.substr(pos, end - pos);
    pos = end + 1;
    ++line_number;
    const std::string where = "line " + std::to_string(line_number);
    if (line.size() > 4096)
      throw InputError(file, where, "PCD header line is too long (not a PCD file?)");
    for (char c : line) {
      if (c != '\t' && c != '\r' &&
          (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126)) {
        throw InputError(file, where, "PCD header contains binary data (not a PCD file?)");
      }
    }
    const std::vector<std::string> t = Tokens(line);
    if (t.empty() || t[0][0] == '#') continue;
    const std::string& key = t[0];
    const std::size_t n = t.size() - 1;
    auto ints = [&](std::vector<int>* out) {
      for (std::size_t i = 1; i < t.size(); ++i) {
        std::int64_t v = 0;
        if (!ParseInt(t[i], &v) || v <= 0 || v > 1'000'000) {
          throw InputError(file, where, key + " entry \"" + t[i] + "\" is not a positive integer");
        }
        out->push_back(static_cast<int>(v));
      }
    };
    auto single = [&](std::int64_t max) {
      std::int64_t v = 0;
      if (n != 1 || !ParseInt(t[1], &v) || v < 0 || v > max) {
        throw InputError(file, where, key + " must be one integer in 0.." + std::to_string(max));
      }
      return v;
    };
    if (key == "VERSION" || key == "VIEWPOINT") {
      // VIEWPOINT is metadata: real captures carry arbitrary ones (PCL's table scene has a 180
      // degree rotation with its points in front of the camera), so points are taken as
      // camera-frame.
      continue;
    } else if (key == "FIELDS") {
      header.fields.assign(t.begin() + 1, t.end());
    } else if (key == "SIZE") {
      ints(&header.sizes);
      for (int s : header.sizes) {
        if (s != 1 && s != 2 && s != 4 && s != 8)
          throw InputError(file, where, "SIZE entries must be 1, 2, 4 or 8");
      }
    } else if (key == "TYPE") {
      for (std::size_t i = 1; i < t.size(); ++i) {
        if (t[i] != "F" && t[i] != "I" && t[i] != "U")
          throw InputError(file, where, "TYPE entries must be F, I or U");
        header.types.push_back(t[i][0]);
      }
    } else if (key == "COUNT") {
      ints(&header.counts);
    } else if (key == "WIDTH") {
      header.width = static_cast<int>(single(kMaxPcdPoints));
      have_width = true;
    } else if (key == "HEIGHT") {
      header.height = static_cast<int>(single(kMaxPcdPoints));
      have_height = true;
    } else if (key == "POINTS") {
      header.points = single(kMaxPcdPoints);
      have_points = true;
    } else if (key == "DATA") {
      if (n != 1 || (t[1] != "ascii" && t[1] != "binary" && t[1] != "binary_compressed")) {
        throw InputError(file, where, "DATA must be ascii, binary or binary_compressed");
      }
      header.data = t[1];
    } else {
      throw InputError(file, where, "unknown PCD header keyword \"" + key + "\" (not a PCD file?)");
    }
  }
  header.data_offset = std::min(pos, bytes.size());
  if (header.fields.empty()) throw InputError(file, "FIELDS", "PCD header has no FIELDS line");
  const std::size_t nf = header.fields.size();
  if (header.counts.empty()) header.counts.assign(nf, 1);  // COUNT is optional (PCD 0.7)
  if (header.sizes.size() != nf || header.types.size() != nf || header.counts.size() != nf) {
    throw InputError(file, "FIELDS",
                     "FIELDS, SIZE, TYPE and COUNT list different numbers of entries");
  }
  if (!have_width) throw InputError(file, "WIDTH", "PCD header has no WIDTH line");
  if (!have_height) header.height = 1;
  if (!have_points) header.points = static_cast<std::int64_t>(header.width) * header.height;
  if (static_cast<std::int64_t>(header.width) * header.height != header.points) {
    throw InputError(file, "POINTS",
                     "WIDTH x HEIGHT = " +
                         std::to_string(static_cast<std::int64_t>(header.width) * header.height) +
                         " but POINTS = " + std::to_string(header.points));
  }
  if (header.points == 0) throw InputError(file, "POINTS", "PCD file has no points");
  for (const char* axis : {"x", "y", "z"}) {
    const int i = header.FieldIndex(axis);
    if (i < 0)
      throw InputError(file, "FIELDS", std::string("PCD file has no \"") + axis + "\" field");
    if (header.types[static_cast<std::size_t>(i)] != 'F' ||
        header.sizes[static_cast<std::size_t>(i)] != 4 ||
        header.counts[static_cast<std::size_t>(i)] != 1) {
      throw InputError(file, "FIELDS",
                       std::string("field \"") + axis + "\" must be one 4-byte float");
    }
  }
  const std::size_t available = bytes.size() - header.data_offset;
  const std::uint64_t expected = static_cast<std::uint64_t>(header.points) * header.point_step();
  if (header.data == "binary" && available < expected) {
    throw InputError(file, "DATA",
                     "truncated: binary data needs " + std::to_string(expected) +
                         " bytes, the file has " + std::to_string(available));
  }
  if (header.data == "binary_compressed") {
    if (available < 8) throw InputError(file, "DATA", "truncated: no compressed-size prefix");
    std::uint32_t compressed = 0, uncompressed = 0;
    std::memcpy(&compressed, bytes.data() + header.data_offset, 4);
    std::memcpy(&uncompressed, bytes.data() + header.data_offset + 4, 4);
    if (uncompressed != expected) {
      throw InputError(file, "DATA",
                       "compressed data unpacks to " + std::to_string(uncompressed) +
                           " bytes, the header needs " + std::to_string(expected));
    }
    if (available - 8 < compressed) {
      throw InputError(file, "DATA",
                       "truncated: compressed data needs " + std::to_string(compressed) +
                           " bytes, the file has " + std::to_string(available - 8));
    }
  }
  return header;
}

OrganizedCloud ReadPcd(const std::filesystem::path& path) {
  const std::string file = path.string();
  const std::string bytes = ReadFileLimited(path, kMaxPcdBytes);
  const PcdHeader header = ParsePcdHeader(bytes, file);

  pcl::PCLPointCloud2 blob;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int version = 0;
  pcl::PCDReader reader;
  if (reader.read(file, blob, origin, orientation, version) != 0) {
    throw InputError(file, "DATA", "PCL could not decode the point data (corrupt or truncated)");
  }
  if (static_cast<std::uint64_t>(blob.width) * blob.height !=
          static_cast<std::uint64_t>(header.points) ||
      blob.data.size() < static_cast<std::size_t>(blob.row_step) * blob.height) {
    throw InputError(file, "DATA", "decoded point data does not match the header");
  }
  auto offset_of = [&](const char* name) -> int {
    for (const auto& f : blob.fields) {
      if (f.name == name) return static_cast<int>(f.offset);
    }
    return -1;
  };
  const int ox = offset_of("x"), oy = offset_of("y"), oz = offset_of("z");
  int orgb = offset_of("rgb");
  if (orgb < 0) orgb = offset_of("rgba");
  OrganizedCloud cloud;
  cloud.width = static_cast<int>(blob.width);
  cloud.height = static_cast<int>(blob.height);
  const std::size_t n = static_cast<std::size_t>(blob.width) * blob.height;
  cloud.points_in_camera.resize(n);
  if (orgb >= 0) cloud.rgb.resize(n);
  for (std::uint32_t r = 0; r < blob.height; ++r) {
    for (std::uint32_t c = 0; c < blob.width; ++c) {
      const std::uint8_t* p = blob.data.data() + static_cast<std::size_t>(r) * blob.row_step +
                              static_cast<std::size_t>(c) * blob.point_step;
      const std::size_t i = static_cast<std::size_t>(r) * blob.width + c;
      float x, y, z;
      std::memcpy(&x, p + ox, 4);
      std::memcpy(&y, p + oy, 4);
      std::memcpy(&z, p + oz, 4);
      cloud.points_in_camera[i] = {x, y, z};
      if (orgb >= 0) {
        std::uint32_t packed;
        std::memcpy(&packed, p + orgb, 4);
        cloud.rgb[i] = {static_cast<std::uint8_t>((packed >> 16) & 0xFF),
                        static_cast<std::uint8_t>((packed >> 8) & 0xFF),
                        static_cast<std::uint8_t>(packed & 0xFF)};
      }
    }
  }
  return cloud;
}

OrganizedCloud LoadCloud(const Dataset& dataset, const Frame& frame) {
  const Sensor& sensor = dataset.manifest().SensorOf(frame);
  const RgbdIntrinsics& in = sensor.intrinsics;
  const std::string manifest = dataset.manifest_path().string();
  OrganizedCloud cloud;
  std::string role;
  if (frame.files.count("cloud")) {
    role = "cloud";
    const std::filesystem::path path = dataset.FilePath(frame, role);
    try {
      cloud = ReadPcd(path);
    } catch (const InputError& e) {
      throw InputError(
          manifest, Dataset::FilePointer(frame, role),
          path.string() + ": " + (e.pointer().empty() ? "" : e.pointer() + ": ") + e.reason());
    }
  } else {
    role = "depth";
    const cv::Mat depth = LoadDepthMetres(dataset, frame);
    cloud.width = depth.cols;
    cloud.height = depth.rows;
    cloud.points_in_camera.resize(static_cast<std::size_t>(depth.cols) *
                                  static_cast<std::size_t>(depth.rows));
    for (int v = 0; v < depth.rows; ++v) {
      for (int u = 0; u < depth.cols; ++u) {
        const float z = depth.at<float>(v, u);
        cloud.points_in_camera[static_cast<std::size_t>(v) * static_cast<std::size_t>(depth.cols) +
                               static_cast<std::size_t>(u)] = {
            static_cast<float>((u - in.cx_px) / in.fx_px * z),
            static_cast<float>((v - in.cy_px) / in.fy_px * z), z};
      }
    }
  }
  if (cloud.width != in.width_px || cloud.height != in.height_px) {
    throw InputError(manifest, Dataset::FilePointer(frame, role),
                     "cloud is " + std::to_string(cloud.width) + "x" +
                         std::to_string(cloud.height) + " but the sensor's intrinsics are for " +
                         std::to_string(in.width_px) + "x" + std::to_string(in.height_px));
  }
  return cloud;
}

}  // namespace toolframe::dataset
