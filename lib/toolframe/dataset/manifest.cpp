#include "toolframe/dataset/manifest.h"

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>

#include "toolframe/core/error.h"
#include "toolframe/core/json.h"

namespace toolframe::dataset {
namespace {

std::optional<Rigid3> FindRigid(const JsonView& parent, const char* key) {
  if (const auto v = parent.Find(key)) return v->RigidTransform();
  return std::nullopt;
}

std::optional<Eigen::Vector3d> FindVector3(const JsonView& parent, const char* key) {
  if (const auto v = parent.Find(key)) return v->Vector3();
  return std::nullopt;
}

std::optional<std::string> FindString(const JsonView& parent, const char* key) {
  if (const auto v = parent.Find(key)) return v->String();
  return std::nullopt;
}

HandShape ParseHandShape(const JsonView& view) {
  if (!view.IsObject()) view.Fail("expected an object {\"type\": \"box\" | \"capsule\", ...}");
  const JsonView type = view.At("type");
  HandShape shape;
  if (type.String() == "box") {
    shape.kind = HandShape::Kind::kBox;
    shape.a_m = view.At("min_m").Vector3();
    shape.b_m = view.At("max_m").Vector3();
    for (int k = 0; k < 3; ++k) {
      if (!(shape.a_m[k] < shape.b_m[k])) {
        view.At("max_m").Fail("each coordinate must exceed min_m's (axis " + std::to_string(k) +
                              ": " + std::to_string(shape.b_m[k]) +
                              " <= " + std::to_string(shape.a_m[k]) + ")");
      }
    }
  } else if (type.String() == "capsule") {
    shape.kind = HandShape::Kind::kCapsule;
    shape.a_m = view.At("from_m").Vector3();
    shape.b_m = view.At("to_m").Vector3();
    shape.radius_m = view.At("radius_m").PositiveNumber();
  } else {
    type.Fail("unknown hand shape \"" + type.String() + "\" (expected \"box\" or \"capsule\")");
  }
  return shape;
}

void MergeToolPrior(const JsonView& view, ToolPrior* prior) {
  if (!view.IsObject()) view.Fail("expected an object");
  if (const auto v = view.Find("name")) prior->name = v->String();
  if (const auto v = view.Find("tip_length_m")) prior->tip_length_m = v->PositiveNumber();
  if (const auto v = view.Find("tip_diameter_m")) prior->tip_diameter_m = v->PositiveNumber();
}

SensorType ParseSensorType(const JsonView& view) {
  const std::string type = view.String();
  if (type == "stereo") return SensorType::kStereo;
  if (type == "mono") return SensorType::kMono;
  if (type == "rgbd") return SensorType::kRgbd;
  if (type == "tactile") return SensorType::kTactile;
  view.Fail("unknown sensor type \"" + type + "\" (expected stereo, mono, rgbd or tactile)");
}

int PositiveInt(const JsonView& view) {
  const std::int64_t v = view.Integer();
  if (v <= 0 || v > 1'000'000)
    view.Fail("must be an integer in 1..1000000, found " + std::to_string(v));
  return static_cast<int>(v);
}

void CheckPathField(const JsonView& view, const std::string& path) {
  if (const auto why = CheckRelativePath(path)) view.Fail(*why);
}

Sensor ParseSensor(const std::string& name, const JsonView& view) {
  if (!view.IsObject()) view.Fail("expected an object");
  Sensor sensor;
  sensor.name = name;
  sensor.type = ParseSensorType(view.At("type"));
  sensor.base_from_camera = FindRigid(view, "base_from_camera");
  switch (sensor.type) {
    case SensorType::kStereo:
    case SensorType::kMono: {
      const JsonView calibration = view.At("calibration");
      sensor.calibration = calibration.NonEmptyString();
      CheckPathField(calibration, sensor.calibration);
      break;
    }
    case SensorType::kRgbd: {
      const JsonView in = view.At("intrinsics");
      sensor.intrinsics.width_px = PositiveInt(in.At("width"));
      sensor.intrinsics.height_px = PositiveInt(in.At("height"));
      sensor.intrinsics.fx_px = in.At("fx").PositiveNumber();
      sensor.intrinsics.fy_px = in.At("fy").PositiveNumber();
      sensor.intrinsics.cx_px = in.At("cx").Number();
      sensor.intrinsics.cy_px = in.At("cy").Number();
      if (const auto v = view.Find("depth_scale_m")) sensor.depth_scale_m = v->PositiveNumber();
      break;
    }
    case SensorType::kTactile: {
      if (const auto units = view.Find("units")) sensor.units = units->String();
      sensor.sensor_from_hand = FindRigid(view, "sensor_from_hand");
      const JsonView layout = view.At("layout");
      if (const auto taxels = layout.Find("taxels")) {
        if (taxels->Size() == 0) taxels->Fail("must list at least one taxel");
        for (std::size_t i = 0; i < taxels->Size(); ++i) {
          const JsonView t = taxels->At(i);
          sensor.layout.taxels.push_back(
              {t.At("position_m").Vector3(), t.At("normal").UnitVector3()});
        }
      } else {
        sensor.layout.rows = PositiveInt(layout.At("rows"));
        sensor.layout.cols = PositiveInt(layout.At("cols"));
        if (const auto pitch = layout.Find("pitch_m"))
          sensor.layout.pitch_m = pitch->PositiveNumber();
      }
      break;
    }
  }
  return sensor;
}

// The file roles a frame of each sensor type must give.
void CheckFileRoles(const Sensor& sensor, const Frame& frame, const JsonView& files) {
  auto require = [&](const char* role) {
    if (!frame.files.count(role)) {
      throw InputError(files.file(), JsonPointerAppend(files.pointer(), role),
                       std::string("missing required key (a ") + SensorTypeName(sensor.type) +
                           " frame needs it)");
    }
  };
  switch (sensor.type) {
    case SensorType::kStereo:
      require("left");
      require("right");
      break;
    case SensorType::kMono:
      require("image");
      break;
    case SensorType::kRgbd:
      if (!frame.files.count("depth") && !frame.files.count("color") &&
          !frame.files.count("cloud")) {
        files.Fail("an rgbd frame needs \"depth\" and/or \"color\", or \"cloud\"");
      }
      break;
    case SensorType::kTactile:
      break;
  }
}

std::string MatrixDifference(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.3g", (a - b).cwiseAbs().maxCoeff());
  return text;
}

Frame ParseFrame(std::size_t index, const JsonView& view, const Manifest& manifest) {
  if (!view.IsObject()) view.Fail("expected an object");
  Frame frame;
  frame.index = index;
  frame.id = view.At("id").NonEmptyString();
  frame.timestamp_ns = view.At("timestamp_ns").Integer();
  const JsonView sensor_view = view.At("sensor");
  frame.sensor = sensor_view.NonEmptyString();
  const auto sensor_it = manifest.sensors.find(frame.sensor);
  if (sensor_it == manifest.sensors.end()) {
    sensor_view.Fail("names no sensor (\"" + frame.sensor + "\" is not a key of /sensors)");
  }
  const Sensor& sensor = sensor_it->second;
  if (const auto grasp = view.Find("grasp")) frame.grasp = grasp->NonEmptyString();

  const auto files = view.Find("files");
  if (files) {
    if (!files->IsObject()) files->Fail("expected an object of role -> relative path");
    for (const std::string& role : files->Keys()) {
      const JsonView path_view = files->At(role);
      const std::string path = path_view.NonEmptyString();
      CheckPathField(path_view, path);
      frame.files[role] = path;
    }
  } else if (sensor.type != SensorType::kTactile) {
    view.At("files");  // throws "missing required key" at /frames/i/files
  }
  if (files) CheckFileRoles(sensor, frame, *files);

  if (const auto demonstration = view.Find("demonstration"))
    frame.demonstration = demonstration->Bool();
  frame.base_from_hand = FindRigid(view, "base_from_hand");
  frame.base_from_camera = FindRigid(view, "base_from_camera");
  const std::optional<Rigid3> camera_from_hand = FindRigid(view, "camera_from_hand");
  const std::optional<Rigid3>& base_from_camera =
      frame.base_from_camera ? frame.base_from_camera : sensor.base_from_camera;
  std::optional<Rigid3> chained;
  if (frame.base_from_hand && base_from_camera) {
    chained = base_from_camera->Inverse() * *frame.base_from_hand;
  }
  if (IsCameraSensor(sensor.type)) {
    if (camera_from_hand && chained) {
      const Eigen::Matrix4d direct = camera_from_hand->ToMatrix();
      const Eigen::Matrix4d through_base = chained->ToMatrix();
      if ((direct - through_base).cwiseAbs().maxCoeff() > kChainAgreementTolerance) {
        view.At("camera_from_hand")
            .Fail("disagrees with base_from_camera^-1 * base_from_hand by " +
                  MatrixDifference(direct, through_base) + " (give one or make them agree)");
      }
    }
    if (camera_from_hand) {
      frame.camera_from_hand = *camera_from_hand;
    } else if (chained) {
      frame.camera_from_hand = *chained;
    } else if (frame.demonstration) {
      frame.has_hand_pose = false;
    } else {
      std::string missing;
      if (!frame.base_from_hand) {
        missing = "base_from_hand";
      } else {
        missing = "base_from_camera (on the frame or on sensor \"" + sensor.name + "\")";
      }
      view.Fail(
          "camera-from-hand chain is incomplete: give camera_from_hand, or base_from_hand with "
          "base_from_camera (or mark a human demonstration with \"demonstration\": true); "
          "missing " +
          missing);
    }
  } else {
    frame.has_hand_pose = false;
  }

  frame.tool = manifest.tool;
  if (const auto tool = view.Find("tool")) MergeToolPrior(*tool, &frame.tool);
  if (const auto joints = view.Find("joint_positions_rad"))
    frame.joint_positions_rad = joints->Numbers();
  frame.target_in_camera = FindVector3(view, "target_in_camera");
  frame.contact_in_camera = FindVector3(view, "contact_in_camera");
  frame.effector_in_camera = FindVector3(view, "effector_in_camera");
  if (const auto action = view.Find("action")) frame.action = action->Numbers();
  if (const auto tactile = view.Find("tactile")) {
    for (const std::string& name : tactile->Keys()) {
      const JsonView values = tactile->At(name);
      const auto it = manifest.sensors.find(name);
      if (it == manifest.sensors.end() || it->second.type != SensorType::kTactile) {
        values.Fail("names no tactile sensor (\"" + name + "\" is not a tactile key of /sensors)");
      }
      frame.tactile[name] = values.Numbers(it->second.layout.ValueCount());
    }
  }
  return frame;
}

}  // namespace

const char* SensorTypeName(SensorType type) {
  switch (type) {
    case SensorType::kStereo:
      return "stereo";
    case SensorType::kMono:
      return "mono";
    case SensorType::kRgbd:
      return "rgbd";
    case SensorType::kTactile:
      return "tactile";
  }
  return "?";
}

bool IsCameraSensor(SensorType type) { return type != SensorType::kTactile; }

std::size_t TactileLayout::ValueCount() const {
  return taxels.empty() ? static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols)
                        : taxels.size();
}

std::vector<std::string> Manifest::GraspIds() const {
  std::vector<std::string> ids;
  std::set<std::string> seen;
  for (const Frame& frame : frames) {
    if (seen.insert(frame.grasp).second) ids.push_back(frame.grasp);
  }
  return ids;
}

std::optional<std::string> CheckRelativePath(const std::string& relative) {
  if (relative.empty()) return "path is empty";
  if (relative.find('\0') != std::string::npos) return "path contains a NUL character";
  if (relative.find('\\') != std::string::npos) {
    return "path \"" + relative + "\" contains a backslash (use / as the separator)";
  }
  if (relative.front() == '/')
    return "path \"" + relative + "\" is absolute (must be relative to the dataset)";
  int depth = 0;
  std::size_t start = 0;
  while (start <= relative.size()) {
    std::size_t end = relative.find('/', start);
    if (end == std::string::npos) end = relative.size();
    const std::string part = relative.substr(start, end - start);
    if (part == "..") {
      if (--depth < 0) return "path \"" + relative + "\" escapes the dataset folder";
    } else if (!part.empty() && part != ".") {
      ++depth;
    }
    start = end + 1;
  }
  if (depth == 0) return "path \"" + relative + "\" names the dataset folder itself, not a file";
  return std::nullopt;
}

Manifest ParseManifest(const nlohmann::json& document, const std::string& file) {
  const JsonView root(document, file);
  if (!root.IsObject()) root.Fail("expected a JSON object at the top level");
  const JsonView format = root.At("format");
  if (format.String() != kDatasetFormat) {
    format.Fail("unsupported format \"" + format.String() + "\" (expected \"" + kDatasetFormat +
                "\")");
  }
  Manifest manifest;
  manifest.name = root.At("name").NonEmptyString();
  if (const auto d = FindString(root, "description")) manifest.description = *d;
  if (const auto robot = root.Find("robot")) {
    if (const auto v = robot->Find("base_frame")) manifest.base_frame = v->NonEmptyString();
    if (const auto v = robot->Find("hand_frame")) manifest.hand_frame = v->NonEmptyString();
    if (const auto shapes = robot->Find("hand_shapes")) {
      if (!shapes->IsArray())
        shapes->Fail("expected an array of {\"type\": \"box\" | \"capsule\", ...}");
      for (std::size_t i = 0; i < shapes->Size(); ++i) {
        manifest.hand_shapes.push_back(ParseHandShape(shapes->At(i)));
      }
    }
  }
  if (const auto tool = root.Find("tool")) MergeToolPrior(*tool, &manifest.tool);

  const JsonView sensors = root.At("sensors");
  if (!sensors.IsObject()) sensors.Fail("expected an object of sensor name -> sensor");
  if (sensors.Size() == 0) sensors.Fail("must define at least one sensor");
  for (const std::string& name : sensors.Keys()) {
    manifest.sensors.emplace(name, ParseSensor(name, sensors.At(name)));
  }

  const JsonView frames = root.At("frames");
  if (!frames.IsArray()) frames.Fail("expected an array of frames");
  if (frames.Size() == 0) frames.Fail("must list at least one frame");
  std::set<std::string> ids;
  manifest.frames.reserve(frames.Size());
  for (std::size_t i = 0; i < frames.Size(); ++i) {
    const JsonView view = frames.At(i);
    Frame frame = ParseFrame(i, view, manifest);
    if (!ids.insert(frame.id).second) {
      view.At("id").Fail("duplicate frame id \"" + frame.id + "\"");
    }
    if (i > 0 && frame.timestamp_ns < manifest.frames.back().timestamp_ns) {
      view.At("timestamp_ns")
          .Fail("timestamps must not decrease: " + std::to_string(frame.timestamp_ns) + " < " +
                std::to_string(manifest.frames.back().timestamp_ns) + " of the frame before");
    }
    manifest.frames.push_back(std::move(frame));
  }
  return manifest;
}

Manifest ReadManifest(const std::string& dataset_dir) {
  const std::filesystem::path path = std::filesystem::path(dataset_dir) / "dataset.json";
  const nlohmann::json document = ReadJsonFile(path);
  return ParseManifest(document, path.string());
}

}  // namespace toolframe::dataset
