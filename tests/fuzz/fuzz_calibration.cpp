// Fuzzes the calibration readers (a strict YAML subset check, then OpenCV's FileStorage, which
// hangs or crashes on some malformed YAML when given it directly).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "toolframe/camera/calibration_io.h"
#include "toolframe/core/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    toolframe::camera::ParseStereoCalibration(text, "stereo.yaml");
  } catch (const toolframe::InputError&) {
  }
  try {
    toolframe::camera::ParseMonoCalibration(text, "camera.yaml");
  } catch (const toolframe::InputError&) {
  }
  return 0;
}
