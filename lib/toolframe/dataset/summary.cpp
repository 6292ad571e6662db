#include "toolframe/dataset/summary.h"

#include <nlohmann/json.hpp>
#include <sstream>

#include "toolframe/dataset/truth.h"

namespace toolframe::dataset {
using nlohmann::ordered_json;

nlohmann::json SummarizeDataset(const Dataset& dataset) {
  const Manifest& m = dataset.manifest();
  nlohmann::json s;
  s["name"] = m.name;
  s["description"] = m.description;
  s["path"] = dataset.root().string();
  s["frames"] = m.frames.size();
  s["grasps"] = m.GraspIds().size();
  s["duration_s"] =
      m.frames.empty()
          ? 0.0
          : static_cast<double>(m.frames.back().timestamp_ns - m.frames.front().timestamp_ns) *
                1e-9;
  nlohmann::json tool = nlohmann::json::object();
  if (!m.tool.name.empty()) tool["name"] = m.tool.name;
  if (m.tool.tip_length_m) tool["tip_length_m"] = *m.tool.tip_length_m;
  if (m.tool.tip_diameter_m) tool["tip_diameter_m"] = *m.tool.tip_diameter_m;
  s["tool"] = tool;

  nlohmann::json sensors = nlohmann::json::object();
  for (const auto& [name, sensor] : m.sensors) {
    nlohmann::json j;
    j["type"] = SensorTypeName(sensor.type);
    std::size_t frames = 0;
    for (const Frame& f : m.frames) frames += f.sensor == name ? 1 : 0;
    j["frames"] = frames;
    switch (sensor.type) {
      case SensorType::kStereo: {
        const camera::StereoCalibration& c = dataset.StereoCalibrationOf(name);
        j["calibration"] = sensor.calibration;
        j["width_px"] = c.left.width_px;
        j["height_px"] = c.left.height_px;
        j["fx_px"] = c.left.fx_px;
        j["rectified"] = c.rectified;
        j["baseline_m"] = c.baseline_m();
        break;
      }
      case SensorType::kMono: {
        const camera::PinholeCamera& c = dataset.MonoCalibrationOf(name);
        j["calibration"] = sensor.calibration;
        j["width_px"] = c.width_px;
        j["height_px"] = c.height_px;
        j["fx_px"] = c.fx_px;
        j["distortion_coefficients"] = c.distortion.size();
        break;
      }
      case SensorType::kRgbd:
        j["width_px"] = sensor.intrinsics.width_px;
        j["height_px"] = sensor.intrinsics.height_px;
        j["fx_px"] = sensor.intrinsics.fx_px;
        j["depth_scale_m"] = sensor.depth_scale_m;
        break;
      case SensorType::kTactile:
        j["values"] = sensor.layout.ValueCount();
        j["units"] = sensor.units;
        break;
    }
    j["static_base_from_camera"] = sensor.base_from_camera.has_value();
    sensors[name] = j;
  }
  s["sensors"] = sensors;

  std::size_t targets = 0, contacts = 0, effectors = 0, joints = 0, actions = 0, tactile = 0;
  for (const Frame& f : m.frames) {
    targets += f.target_in_camera ? 1 : 0;
    contacts += f.contact_in_camera ? 1 : 0;
    effectors += f.effector_in_camera ? 1 : 0;
    joints += f.joint_positions_rad.empty() ? 0 : 1;
    actions += f.action.empty() ? 0 : 1;
    tactile += f.tactile.empty() ? 0 : 1;
  }
  s["frames_with"] = {{"target_in_camera", targets},
                      {"contact_in_camera", contacts},
                      {"effector_in_camera", effectors},
                      {"joint_positions_rad", joints},
                      {"action", actions},
                      {"tactile", tactile}};
  s["truth"] = dataset.has_truth();
  return s;
}

std::string FormatSummary(const nlohmann::json& s) {
  std::ostringstream out;
  auto line = [&](const std::string& key, const std::string& value) {
    out << key << std::string(key.size() < 12 ? 12 - key.size() : 1, ' ') << value << "\n";
  };
  line("dataset", s["name"].get<std::string>());
  if (!s["description"].get<std::string>().empty())
    line("description", s["description"].get<std::string>());
  line("frames", std::to_string(s["frames"].get<std::size_t>()));
  line("grasps", std::to_string(s["grasps"].get<std::size_t>()));
  std::ostringstream duration;
  duration << s["duration_s"].get<double>() << " s";
  line("duration", duration.str());
  if (!s["tool"].empty()) line("tool", s["tool"].dump());
  for (const auto& [name, j] : s["sensors"].items()) {
    std::ostringstream d;
    d << name << ": " << j["type"].get<std::string>() << ", " << j["frames"] << " frames";
    if (j.contains("width_px")) d << ", " << j["width_px"] << "x" << j["height_px"] << " px";
    if (j.contains("fx_px")) d << ", fx " << j["fx_px"].get<double>() << " px";
    if (j.contains("baseline_m")) {
      d << ", baseline " << j["baseline_m"].get<double>() << " m, "
        << (j["rectified"].get<bool>() ? "rectified" : "raw (rectified on load)");
    }
    if (j.contains("values")) d << ", " << j["values"] << " values";
    line("sensor", d.str());
  }
  std::ostringstream with;
  bool first = true;
  for (const auto& [key, count] : s["frames_with"].items()) {
    if (count.get<std::size_t>() == 0) continue;
    with << (first ? "" : ", ") << key << " " << count.get<std::size_t>();
    first = false;
  }
  if (!first) line("per frame", with.str());
  line("truth", s["truth"].get<bool>() ? "truth.json present" : "none");
  return out.str();
}

}  // namespace toolframe::dataset
