#include "toolframe/dataset/validate.h"

#include <algorithm>
#include <atomic>
#include <thread>

#include "toolframe/core/error.h"
#include "toolframe/core/progress.h"
#include "toolframe/dataset/cloud.h"
#include "toolframe/dataset/dataset.h"
#include "toolframe/dataset/images.h"
#include "toolframe/dataset/truth.h"

namespace toolframe::dataset {
namespace {

Problem FromError(const InputError& e) { return {e.file(), e.pointer(), e.reason()}; }

// Checks one frame's files; returns its problems.
std::vector<Problem> CheckFrame(const Dataset& dataset, const Frame& frame, bool decode,
                                std::size_t* files_checked) {
  std::vector<Problem> problems;
  const Sensor& sensor = dataset.manifest().SensorOf(frame);
  auto guard = [&](auto&& check) {
    try {
      check();
    } catch (const InputError& e) {
      problems.push_back(FromError(e));
    } catch (const std::exception& e) {
      // e.g. bad_alloc from a decoder: still a problem of this frame, not a crash
      problems.push_back({dataset.manifest_path().string(),
                          "/frames/" + std::to_string(frame.index),
                          std::string("cannot read frame: ") + e.what()});
    }
  };
  for (const auto& entry : frame.files) {
    const std::string& role = entry.first;  // a named copy: clang 14 cannot capture a binding
    guard([&] {
      dataset.FilePath(frame, role);
      ++*files_checked;
    });
  }
  if (!decode || !problems.empty()) return problems;

  switch (sensor.type) {
    case SensorType::kStereo: {
      const camera::StereoCalibration& calibration = dataset.StereoCalibrationOf(sensor.name);
      guard([&] {
        CheckImageSize(dataset, frame, "left", LoadImage(dataset, frame, "left"),
                       calibration.left.width_px, calibration.left.height_px);
      });
      guard([&] {
        CheckImageSize(dataset, frame, "right", LoadImage(dataset, frame, "right"),
                       calibration.right.width_px, calibration.right.height_px);
      });
      break;
    }
    case SensorType::kMono: {
      const camera::PinholeCamera& camera = dataset.MonoCalibrationOf(sensor.name);
      guard([&] {
        CheckImageSize(dataset, frame, "image", LoadImage(dataset, frame, "image"), camera.width_px,
                       camera.height_px);
      });
      break;
    }
    case SensorType::kRgbd: {
      const RgbdIntrinsics& in = sensor.intrinsics;
      if (frame.files.count("cloud")) guard([&] { LoadCloud(dataset, frame); });
      if (frame.files.count("depth")) {
        guard([&] {
          CheckImageSize(dataset, frame, "depth", LoadDepthMetres(dataset, frame), in.width_px,
                         in.height_px);
        });
      }
      if (frame.files.count("color")) {
        guard([&] {
          CheckImageSize(dataset, frame, "color", LoadImage(dataset, frame, "color"), in.width_px,
                         in.height_px);
        });
      }
      break;
    }
    case SensorType::kTactile:
      break;
  }
  return problems;
}

}  // namespace

std::string Problem::ToString() const { return FormatInputError(file, pointer, reason); }

bool ValidateOptions::Validate(std::string* why) const {
  if (threads < 0 || threads > 256) {
    *why = "threads must be in 0..256";
    return false;
  }
  return true;
}

ValidationReport ValidateDataset(const std::filesystem::path& dir, const ValidateOptions& options) {
  ValidationReport report;
  std::optional<Dataset> opened;
  try {
    opened = Dataset::Open(dir);
  } catch (const InputError& e) {
    report.problems.push_back(FromError(e));
    return report;
  }
  const Dataset& dataset = *opened;
  report.frames = dataset.size();

  // Frames are checked in parallel; each writes only its own slot, merged in frame order below.
  const unsigned hardware = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t threads = std::min<std::size_t>(
      options.threads > 0 ? static_cast<std::size_t>(options.threads) : hardware,
      std::max<std::size_t>(1, dataset.size()));
  std::vector<std::vector<Problem>> per_frame(dataset.size());
  std::vector<std::size_t> files_per_thread(threads, 0);
  std::atomic<std::size_t> next{0};
  Progress progress("validate", dataset.size(), stderr, options.progress);
  auto worker = [&](std::size_t t) {
    for (std::size_t i = next++; i < dataset.size(); i = next++) {
      per_frame[i] =
          CheckFrame(dataset, dataset.frame(i), options.decode_files, &files_per_thread[t]);
      progress.Advance();
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < threads; ++t) pool.emplace_back(worker, t);
  worker(0);
  for (std::thread& thread : pool) thread.join();
  progress.Finish();
  for (auto& problems : per_frame) {
    report.problems.insert(report.problems.end(), problems.begin(), problems.end());
  }
  for (std::size_t n : files_per_thread) report.files_checked += n;

  // A tactile recording (docs/dataset-format.md): the frames with readings of one tactile sensor
  // give their commanded `action` all with one length, or none of them (a learner pairs readings
  // with actions frame by frame).
  for (const auto& [name, sensor] : dataset.manifest().sensors) {
    if (sensor.type != SensorType::kTactile) continue;
    const Frame* first = nullptr;
    for (const Frame& f : dataset.frames()) {
      if (f.tactile.count(name) == 0) continue;
      if (!first) {
        first = &f;
        continue;
      }
      if (f.action.size() != first->action.size()) {
        report.problems.push_back({dataset.manifest_path().string(),
                                   "/frames/" + std::to_string(f.index) + "/action",
                                   std::to_string(f.action.size()) + " numbers, but frame \"" +
                                       first->id + "\" (the first with readings of \"" + name +
                                       "\") has " + std::to_string(first->action.size()) +
                                       ": a tactile recording gives every frame's action or none"});
        break;  // one line per sensor
      }
    }
  }

  if (dataset.has_truth()) {
    try {
      const Truth truth = ReadTruth(dataset.truth_path());
      CheckTruthAgainst(truth, dataset.manifest(), dataset.truth_path().string());
      report.truth_checked = true;
    } catch (const InputError& e) {
      report.problems.push_back(FromError(e));
    }
  }
  return report;
}

}  // namespace toolframe::dataset
