// Reading and writing calibration files: OpenCV FileStorage YAML, the contract of
// docs/dataset-format.md ("Calibration files"); details in docs/camera.md. No OpenCV types here.
//
//   mono:   image_width, image_height, K, D
//   stereo: image_width, image_height, K1, D1, K2, D2, R, T, and optional rectified (0 or 1,
//           default 0). x_right = R x_left + T, T in metres.
//
// Matrices are `!!opencv-matrix` maps (rows, cols, dt, data) with dt one of u c w s i f d (one
// channel). K is 3x3 [fx 0 cx; 0 fy cy; 0 0 1] (skew rejected); D is 1xN or Nx1 with N in
// kDistortionSizes (a 0x0 matrix means no distortion); R is 3x3; T is 3x1 or 1x3. Unknown keys
// are ignored; a key given twice is rejected. The text must be in the YAML subset cv::FileStorage
// writes (ASCII, one document, no block sequences, aliases or other tags: docs/camera.md), checked
// before OpenCV parses it because OpenCV's parser hangs or crashes on some other input.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "toolframe/camera/pinhole.h"
#include "toolframe/camera/stereo.h"

namespace toolframe::camera {

// Largest calibration file read: 1 MiB (a stereo calibration is about 1.5 kB); larger files are
// refused before they are read.
inline constexpr std::uintmax_t kMaxCalibrationBytes = 1u << 20;

// Read and check a calibration file. Every problem (missing, over the size limit, empty, not
// YAML, a YAML syntax error, a missing key, a wrong matrix shape, a non-number or non-finite
// entry, skew, fx <= 0, R not a rotation within 1e-6, a bad rig, a `rectified: 1` file that is
// not rectified, ...) throws InputError(file, key, reason) with the key ("K1", "R", or "" for
// the whole file) and a one-line reason. No cv::Exception escapes. The result passes Check().
PinholeCamera ReadMonoCalibration(const std::filesystem::path& path);
StereoCalibration ReadStereoCalibration(const std::filesystem::path& path);

// The same on text already in memory; `file` names the source in errors.
PinholeCamera ParseMonoCalibration(std::string_view text, const std::string& file);
StereoCalibration ParseStereoCalibration(std::string_view text, const std::string& file);

// The YAML text of a calibration, keys in the order above (stereo: rectified after
// image_height), doubles with 17 significant digits (exact round trip). An empty distortion is
// written as five zeros, the form cv::stereoCalibrate writes. Throws std::invalid_argument when
// the calibration fails Check() (a programmer error: it was built in code).
std::string MonoCalibrationToYaml(const PinholeCamera& camera);
std::string StereoCalibrationToYaml(const StereoCalibration& calibration);

// Writes the YAML text with WriteFileAtomic (InputError on I/O failure; std::invalid_argument as
// above).
void WriteMonoCalibration(const std::filesystem::path& path, const PinholeCamera& camera);
void WriteStereoCalibration(const std::filesystem::path& path,
                            const StereoCalibration& calibration);

}  // namespace toolframe::camera
