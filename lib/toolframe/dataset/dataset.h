// The loader detectors use: a validated manifest, its calibrations, and paths to lazily decoded
// files.
//
// Dataset::Open reads dataset.json and every calibration file it names and checks them (structure,
// rigid matrices, paths, chain, calibration against the manifest). Images and clouds are decoded
// only when a detector asks (images.h, cloud.h), so opening a dataset of thousands of frames is
// cheap. ValidateDataset (validate.h) additionally decodes every file.
#pragma once

#include <filesystem>
#include <map>
#include <string>

#include "toolframe/camera/pinhole.h"
#include "toolframe/camera/stereo.h"
#include "toolframe/dataset/manifest.h"

namespace toolframe::dataset {

class Dataset {
 public:
  // Throws InputError naming the file and field on the first problem.
  static Dataset Open(const std::filesystem::path& dir);

  const std::filesystem::path& root() const { return root_; }
  const std::filesystem::path& manifest_path() const { return manifest_path_; }
  const Manifest& manifest() const { return manifest_; }

  std::size_t size() const { return manifest_.frames.size(); }
  const Frame& frame(std::size_t index) const { return manifest_.frames.at(index); }
  const std::vector<Frame>& frames() const { return manifest_.frames; }

  // Absolute path of a dataset-relative path after resolving symlinks; InputError(manifest,
  // `pointer`, reason) when it leaves the dataset folder or does not exist.
  std::filesystem::path Resolve(const std::string& relative, const std::string& pointer) const;
  // Path of the file a frame gives for `role` ("left", "image", "cloud", ...); InputError when the
  // frame has no such role or the file does not exist.
  std::filesystem::path FilePath(const Frame& frame, const std::string& role) const;
  // "/frames/<index>/files/<role>": where the manifest names that file.
  static std::string FilePointer(const Frame& frame, const std::string& role);

  // Calibrations, read once in Open. Precondition: the sensor exists and has that type.
  const camera::StereoCalibration& StereoCalibrationOf(const std::string& sensor) const;
  const camera::PinholeCamera& MonoCalibrationOf(const std::string& sensor) const;

  // truth.json beside the manifest, if any (read it with ReadTruth; detectors never do).
  std::filesystem::path truth_path() const { return root_ / "truth.json"; }
  bool has_truth() const;

 private:
  std::filesystem::path root_;            // as given
  std::filesystem::path canonical_root_;  // symlinks resolved, for containment checks
  std::filesystem::path manifest_path_;
  Manifest manifest_;
  std::map<std::string, camera::StereoCalibration> stereo_;
  std::map<std::string, camera::PinholeCamera> mono_;
};

}  // namespace toolframe::dataset
