// Lazily decoded frame images (OpenCV). Include only where images are used: this header pulls in
// <opencv2/core.hpp>, the manifest and loader headers do not.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "toolframe/dataset/dataset.h"

namespace toolframe::camera {
class StereoRectifier;
struct RectifiedStereo;
}  // namespace toolframe::camera

namespace toolframe::dataset {

// Largest image file toolframe decodes: 256 MiB (a 16-bit 8K x 8K frame is 128 MiB uncompressed).
inline constexpr std::uintmax_t kMaxImageBytes = 256ull << 20;

// Decodes the file a frame gives for `role` (imread flags: cv::IMREAD_*; default keeps depth and
// channels). Throws InputError(manifest, /frames/i/files/role, reason) when the file is missing,
// leaves the dataset, is not a decodable image, or is truncated (a PNG without IEND, a JPEG without
// its end-of-image marker: OpenCV would otherwise return a grey-filled picture).
cv::Mat LoadImage(const Dataset& dataset, const Frame& frame, const std::string& role,
                  int imread_flags = -1);

// Depth of an rgbd frame's "depth" file (16-bit PNG, value x depth_scale_m = metres) as CV_32F
// metres, with 0 (no measurement) as NaN. Throws InputError when not a 16-bit single-channel image.
cv::Mat LoadDepthMetres(const Dataset& dataset, const Frame& frame);

// InputError at /frames/i/files/role when `image` is not width_px x height_px (the calibration's
// size).
void CheckImageSize(const Dataset& dataset, const Frame& frame, const std::string& role,
                    const cv::Mat& image, int width_px, int height_px);

// Rectified stereo pairs of one stereo sensor. Builds the rectification maps once (identity when
// the calibration says rectified: 1) and applies them to every frame's pair.
class StereoSource {
 public:
  // Keeps a pointer to `dataset`: the Dataset must outlive the source (and not be moved from).
  StereoSource(const Dataset& dataset, const std::string& sensor);
  ~StereoSource();
  StereoSource(StereoSource&&) noexcept;
  StereoSource& operator=(StereoSource&&) noexcept;

  struct Pair {
    cv::Mat left, right;  // rectified, as decoded (grey or colour)
  };
  // Precondition: frame.sensor is this source's sensor.
  Pair Load(const Frame& frame) const;
  // The rectified geometry: intrinsics, baseline, disparity-to-depth, rectified_left_from_left.
  const camera::RectifiedStereo& rectified() const;

 private:
  const Dataset* dataset_;
  std::string sensor_;
  std::unique_ptr<camera::StereoRectifier> rectifier_;
};

}  // namespace toolframe::dataset
