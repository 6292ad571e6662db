#include "toolframe/cli/video_command.h"

#include <unistd.h>

#include <filesystem>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "toolframe/camera/calibration_io.h"
#include "toolframe/cli/app.h"
#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"

namespace toolframe::cli {

namespace fs = std::filesystem;

int RunFromVideo(const FromVideoOptions& o, std::ostream& out, std::ostream& err) {
  if (o.every < 1 || o.max_frames < 0 || o.jpeg_quality < 1 || o.jpeg_quality > 100) {
    err << "error: --every >= 1, --max-frames >= 0, --jpeg-quality in 1..100\n";
    return kExitBadInput;
  }
  std::error_code ec;
  if (!fs::is_regular_file(o.video, ec)) {
    err << "error: " << o.video << ": no such video file\n";
    return kExitBadInput;
  }
  const fs::path out_dir(o.out_dir);
  if (fs::exists(out_dir, ec) && !(fs::is_directory(out_dir, ec) && fs::is_empty(out_dir, ec))) {
    err << "error: " << o.out_dir << ": exists and is not an empty folder: choose a new one\n";
    return kExitBadInput;
  }
  std::optional<camera::PinholeCamera> given;
  if (!o.calibration.empty()) {
    try {
      given = camera::ReadMonoCalibration(o.calibration);
    } catch (const InputError& e) {
      err << "error: " << e.what() << "\n";
      return kExitBadInput;
    }
  }
  cv::VideoCapture video(o.video);
  if (!video.isOpened()) {
    err << "error: " << o.video << ": OpenCV cannot open it as a video\n";
    return kExitBadInput;
  }
  const double fps = video.get(cv::CAP_PROP_FPS) > 0 ? video.get(cv::CAP_PROP_FPS) : 30.0;
  const fs::path temp = (out_dir.parent_path().empty() ? fs::path(".") : out_dir.parent_path()) /
                        (out_dir.filename().string() + ".partial-" + std::to_string(::getpid()));
  fs::remove_all(temp, ec);
  fs::create_directories(temp / "images", ec);
  fs::create_directories(temp / "calib", ec);
  if (ec) {
    err << "error: " << temp.string() << ": cannot create the folder: " << ec.message() << "\n";
    return kExitBadInput;
  }
  nlohmann::ordered_json frames = nlohmann::ordered_json::array();
  cv::Mat image;
  cv::Size size;
  int index = 0, kept = 0;
  try {
    while (video.read(image)) {
      if (image.empty()) break;
      if (size.area() == 0) size = image.size();
      if (image.size() != size) {
        throw InputError(o.video, "frame " + std::to_string(index),
                         "its size differs from the first frame's");
      }
      if (index % o.every == 0) {
        std::ostringstream id;
        id << std::setw(5) << std::setfill('0') << kept;
        const std::string file = "images/" + id.str() + ".jpg";
        std::vector<std::uint8_t> bytes;
        cv::imencode(".jpg", image, bytes, {cv::IMWRITE_JPEG_QUALITY, o.jpeg_quality});
        WriteFileAtomic(temp / file, std::string_view(reinterpret_cast<const char*>(bytes.data()),
                                                      bytes.size()));
        frames.push_back({{"id", id.str()},
                          {"timestamp_ns", static_cast<std::int64_t>(index / fps * 1e9)},
                          {"sensor", "camera"},
                          {"grasp", "video"},
                          {"demonstration", true},
                          {"files", {{"image", file}}}});
        ++kept;
        if (o.max_frames > 0 && kept >= o.max_frames) break;
      }
      ++index;
    }
    if (kept < 2) throw InputError(o.video, "", "fewer than two frames could be decoded");
    camera::PinholeCamera cam;
    if (given) {
      cam = *given;
      if (cam.width_px != size.width || cam.height_px != size.height) {
        throw InputError(o.calibration, "image_width",
                         "the calibration is for " + std::to_string(cam.width_px) + "x" +
                             std::to_string(cam.height_px) + ", the video is " +
                             std::to_string(size.width) + "x" + std::to_string(size.height));
      }
    } else {
      cam.width_px = size.width;
      cam.height_px = size.height;
      cam.fx_px = cam.fy_px = size.width;
      cam.cx_px = (size.width - 1) / 2.0;
      cam.cy_px = (size.height - 1) / 2.0;
    }
    camera::WriteMonoCalibration(temp / "calib" / "camera.yaml", cam);
    const std::string name = o.name.empty() ? fs::path(o.video).stem().string() : o.name;
    nlohmann::ordered_json manifest = {
        {"format", "toolframe.dataset/1"},
        {"name", name},
        {"description",
         "Frames of " + fs::path(o.video).filename().string() +
             (given ? "" : " (nominal calibration: f = image width, no distortion)")},
        {"robot", {{"base_frame", "base"}, {"hand_frame", "hand"}}},
        {"sensors", {{"camera", {{"type", "mono"}, {"calibration", "calib/camera.yaml"}}}}},
        {"frames", frames}};
    WriteFileAtomic(temp / "dataset.json", manifest.dump(2) + "\n");
    if (fs::exists(out_dir, ec)) fs::remove(out_dir, ec);
    fs::rename(temp, out_dir, ec);
    if (ec) throw InputError(o.out_dir, "", "cannot move the dataset into place: " + ec.message());
  } catch (const InputError& e) {
    fs::remove_all(temp, ec);
    err << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  out << "wrote " << o.out_dir << ": " << kept << " frames of " << size.width << "x" << size.height
      << (given ? "" : " (nominal calibration)") << "\n";
  return kExitOk;
}

}  // namespace toolframe::cli
