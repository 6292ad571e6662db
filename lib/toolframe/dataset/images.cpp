#include "toolframe/dataset/images.h"

#include <opencv2/imgcodecs.hpp>
#include <string_view>

#include "toolframe/camera/rectify.h"
#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"

namespace toolframe::dataset {
namespace {

bool StartsWith(std::string_view data, std::string_view prefix) {
  return data.size() >= prefix.size() && data.substr(0, prefix.size()) == prefix;
}

// Truncation checks OpenCV's decoders do not make: libjpeg fills a truncated JPEG with grey and
// warns.
std::optional<std::string> CheckComplete(std::string_view data) {
  if (StartsWith(data, "\x89PNG\r\n\x1a\n")) {
    if (data.size() < 20 || data.substr(data.size() - 12, 8).substr(4) != "IEND") {
      return "truncated PNG (no IEND chunk at the end)";
    }
  } else if (StartsWith(data, "\xFF\xD8")) {
    // The end-of-image marker, allowing a little trailing padding some encoders append.
    const std::size_t tail = data.size() > 4096 ? data.size() - 4096 : 0;
    const std::size_t end_marker = data.rfind("\xFF\xD9");
    if (end_marker == std::string_view::npos || end_marker < tail) {
      return "truncated JPEG (no end-of-image marker)";
    }
  }
  return std::nullopt;
}

}  // namespace

cv::Mat LoadImage(const Dataset& dataset, const Frame& frame, const std::string& role,
                  int imread_flags) {
  const std::filesystem::path path = dataset.FilePath(frame, role);
  const std::string pointer = Dataset::FilePointer(frame, role);
  const std::string manifest = dataset.manifest_path().string();
  std::string data;
  try {
    data = ReadFileLimited(path, kMaxImageBytes);
  } catch (const InputError& e) {
    throw InputError(manifest, pointer, path.string() + ": " + e.reason());
  }
  if (data.empty()) throw InputError(manifest, pointer, path.string() + ": image file is empty");
  if (const auto why = CheckComplete(data))
    throw InputError(manifest, pointer, path.string() + ": " + *why);
  cv::Mat image;
  try {
    const cv::Mat buffer(1, static_cast<int>(data.size()), CV_8UC1, data.data());
    image = cv::imdecode(buffer, imread_flags);
  } catch (const cv::Exception& e) {
    throw InputError(manifest, pointer, path.string() + ": cannot decode image: " + e.msg);
  }
  if (image.empty()) {
    throw InputError(manifest, pointer,
                     path.string() + ": not a decodable image (PNG, JPEG, TIFF, BMP ...)");
  }
  return image;
}

cv::Mat LoadDepthMetres(const Dataset& dataset, const Frame& frame) {
  const cv::Mat raw = LoadImage(dataset, frame, "depth", cv::IMREAD_UNCHANGED);
  if (raw.type() != CV_16UC1) {
    throw InputError(dataset.manifest_path().string(), Dataset::FilePointer(frame, "depth"),
                     "depth image must be 16-bit single-channel, found " +
                         std::to_string(raw.channels()) + " channel(s) of " +
                         std::to_string(raw.elemSize1() * 8) + " bits");
  }
  const double scale = dataset.manifest().SensorOf(frame).depth_scale_m;
  cv::Mat metres(raw.size(), CV_32FC1);
  for (int r = 0; r < raw.rows; ++r) {
    const auto* in = raw.ptr<std::uint16_t>(r);
    auto* out = metres.ptr<float>(r);
    for (int c = 0; c < raw.cols; ++c) {
      out[c] =
          in[c] == 0 ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(in[c] * scale);
    }
  }
  return metres;
}

void CheckImageSize(const Dataset& dataset, const Frame& frame, const std::string& role,
                    const cv::Mat& image, int width_px, int height_px) {
  if (image.cols != width_px || image.rows != height_px) {
    throw InputError(dataset.manifest_path().string(), Dataset::FilePointer(frame, role),
                     "image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                         " but the calibration is for " + std::to_string(width_px) + "x" +
                         std::to_string(height_px));
  }
}

StereoSource::StereoSource(const Dataset& dataset, const std::string& sensor)
    : dataset_(&dataset),
      sensor_(sensor),
      rectifier_(std::make_unique<camera::StereoRectifier>(dataset.StereoCalibrationOf(sensor))) {}

StereoSource::~StereoSource() = default;
StereoSource::StereoSource(StereoSource&&) noexcept = default;
StereoSource& StereoSource::operator=(StereoSource&&) noexcept = default;

StereoSource::Pair StereoSource::Load(const Frame& frame) const {
  const cv::Mat left = LoadImage(*dataset_, frame, "left");
  const cv::Mat right = LoadImage(*dataset_, frame, "right");
  const camera::StereoCalibration& calibration = dataset_->StereoCalibrationOf(sensor_);
  CheckImageSize(*dataset_, frame, "left", left, calibration.left.width_px,
                 calibration.left.height_px);
  CheckImageSize(*dataset_, frame, "right", right, calibration.right.width_px,
                 calibration.right.height_px);
  Pair pair;
  rectifier_->Rectify(left, right, &pair.left, &pair.right);
  return pair;
}

const camera::RectifiedStereo& StereoSource::rectified() const { return rectifier_->rectified(); }

}  // namespace toolframe::dataset
