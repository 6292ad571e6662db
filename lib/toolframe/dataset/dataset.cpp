#include "toolframe/dataset/dataset.h"

#include "toolframe/camera/calibration_io.h"
#include "toolframe/core/error.h"
#include "toolframe/core/json.h"

namespace toolframe::dataset {
namespace fs = std::filesystem;

namespace {

bool IsInside(const fs::path& canonical_root, const fs::path& canonical_path) {
  auto root_it = canonical_root.begin();
  auto path_it = canonical_path.begin();
  for (; root_it != canonical_root.end(); ++root_it, ++path_it) {
    if (path_it == canonical_path.end() || *root_it != *path_it) return false;
  }
  return true;
}

}  // namespace

Dataset Dataset::Open(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw InputError(dir.string(), "",
                     fs::exists(dir, ec) ? "not a directory" : "dataset folder does not exist");
  }
  Dataset dataset;
  dataset.root_ = dir;
  dataset.canonical_root_ = fs::canonical(dir, ec);
  if (ec) throw InputError(dir.string(), "", "cannot resolve the dataset folder: " + ec.message());
  dataset.manifest_path_ = dir / "dataset.json";
  dataset.manifest_ = ReadManifest(dir.string());

  for (const auto& [name, sensor] : dataset.manifest_.sensors) {
    const std::string pointer =
        JsonPointerAppend(JsonPointerAppend("/sensors", name), "calibration");
    if (sensor.type == SensorType::kStereo) {
      dataset.stereo_.emplace(
          name, camera::ReadStereoCalibration(dataset.Resolve(sensor.calibration, pointer)));
    } else if (sensor.type == SensorType::kMono) {
      dataset.mono_.emplace(
          name, camera::ReadMonoCalibration(dataset.Resolve(sensor.calibration, pointer)));
    }
  }
  return dataset;
}

fs::path Dataset::Resolve(const std::string& relative, const std::string& pointer) const {
  if (const auto why = CheckRelativePath(relative)) {
    throw InputError(manifest_path_.string(), pointer, *why);
  }
  fs::path path = root_ / relative;
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    throw InputError(manifest_path_.string(), pointer, "file \"" + relative + "\" does not exist");
  }
  const fs::path canonical = fs::canonical(path, ec);
  if (ec) {
    throw InputError(manifest_path_.string(), pointer,
                     "cannot resolve \"" + relative + "\": " + ec.message());
  }
  if (!IsInside(canonical_root_, canonical)) {
    throw InputError(manifest_path_.string(), pointer,
                     "file \"" + relative + "\" resolves outside the dataset folder (a symlink?)");
  }
  if (!fs::is_regular_file(canonical, ec)) {
    throw InputError(manifest_path_.string(), pointer,
                     "\"" + relative + "\" is not a regular file");
  }
  return path;
}

std::string Dataset::FilePointer(const Frame& frame, const std::string& role) {
  return JsonPointerAppend("/frames/" + std::to_string(frame.index) + "/files", role);
}

fs::path Dataset::FilePath(const Frame& frame, const std::string& role) const {
  const auto it = frame.files.find(role);
  if (it == frame.files.end()) {
    throw InputError(manifest_path_.string(), FilePointer(frame, role),
                     "frame has no file for this role");
  }
  return Resolve(it->second, FilePointer(frame, role));
}

const camera::StereoCalibration& Dataset::StereoCalibrationOf(const std::string& sensor) const {
  return stereo_.at(sensor);
}

const camera::PinholeCamera& Dataset::MonoCalibrationOf(const std::string& sensor) const {
  return mono_.at(sensor);
}

bool Dataset::has_truth() const {
  std::error_code ec;
  return fs::exists(truth_path(), ec);
}

}  // namespace toolframe::dataset
