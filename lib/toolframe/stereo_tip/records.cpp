#include "toolframe/stereo_tip/records.h"

#include <fstream>
#include <sstream>

#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"
#include "toolframe/core/json.h"
#include "toolframe/core/json_lines.h"

namespace toolframe::stereo_tip {
namespace {

nlohmann::ordered_json Vec(const Eigen::VectorXd& v) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v(i));
  return out;
}

Status ParseStatus(const std::string& s, const std::string& file, std::size_t line) {
  for (Status st : {Status::kFound, Status::kNotFound, Status::kRejected, Status::kFailed})
    if (s == StatusName(st)) return st;
  throw InputError(file, "line " + std::to_string(line) + ": /status",
                   "unknown status \"" + s + "\" (found, not found, rejected, failed)");
}

template <int N>
Eigen::Matrix<double, N, 1> ReadVec(const nlohmann::json& j, const char* key,
                                    const std::string& file, std::size_t line) {
  const std::string where = "line " + std::to_string(line) + ": /" + key;
  if (!j.contains(key) || !j.at(key).is_array() || j.at(key).size() != N)
    throw InputError(file, where, "expected an array of " + std::to_string(N) + " numbers");
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) {
    if (!j.at(key).at(static_cast<std::size_t>(i)).is_number())
      throw InputError(file, where, "expected numbers");
    v(i) = j.at(key).at(static_cast<std::size_t>(i)).get<double>();
  }
  return v;
}

}  // namespace

nlohmann::ordered_json DetectionToJson(const Detection& d) {
  nlohmann::ordered_json j;
  j["format"] = kDetectionsFormat;
  j["frame"] = d.frame_id;
  j["grasp"] = d.grasp;
  j["status"] = StatusName(d.status);
  j["reason"] = d.reason;
  if (d.has_geometry) {
    j["aspect_ratio"] = d.aspect_ratio;
    j["tip_px"] = {{"left", Vec(d.tip_px_left)}};
    j["second_px"] = {{"left", Vec(d.second_px_left)}};
    if (d.has_right) {
      j["tip_px"]["right"] = Vec(d.tip_px_right);
      j["second_px"]["right"] = Vec(d.second_px_right);
    }
  }
  if (d.has_3d) {
    j["checks_passed"] = d.checks_passed;
    j["check_reason"] = d.check_reason;
    j["measured_length_m"] = d.measured_length_m;
    j["bit_ends_at_hand"] = d.bit_ends_at_hand;
    j["tip_in_camera"] = Vec(d.tip_in_camera);
    j["axis_in_camera"] = Vec(d.axis_in_camera);
  }
  if (d.hand_from_tip) {
    j["tip_in_hand"] = Vec(d.hand_from_tip->translation);
    j["axis_in_hand"] = Vec(d.hand_from_tip->RotationMatrix().col(2));
    const Eigen::Matrix4d m = d.hand_from_tip->ToMatrix();
    nlohmann::ordered_json rows = nlohmann::ordered_json::array();
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) rows.push_back(m(r, c));
    j["hand_from_tip"] = rows;
  }
  j["times_ms"] = {{"load", d.times.load},
                   {"disparity", d.times.disparity},
                   {"segmentation", d.times.segmentation},
                   {"levelset", d.times.levelset},
                   {"extension", d.times.extension},
                   {"right", d.times.right},
                   {"geometry", d.times.geometry},
                   {"total", d.times.total}};
  return j;
}

Detection DetectionFromJson(const nlohmann::json& j, const std::string& file, std::size_t line) {
  const std::string at = "line " + std::to_string(line) + ": ";
  if (!j.is_object()) throw InputError(file, at + "/", "expected a JSON object");
  if (j.value("format", "") != kDetectionsFormat)
    throw InputError(file, at + "/format", std::string("expected \"") + kDetectionsFormat + "\"");
  Detection d;
  try {
    d.frame_id = j.at("frame").get<std::string>();
    d.grasp = j.at("grasp").get<std::string>();
    d.status = ParseStatus(j.at("status").get<std::string>(), file, line);
    d.reason = j.at("reason").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file, at + "/", std::string("frame, grasp, status, reason: ") + e.what());
  }
  if (j.contains("aspect_ratio")) {
    d.has_geometry = true;
    d.aspect_ratio = j.at("aspect_ratio").get<double>();
  }
  if (j.contains("tip_in_camera")) {
    d.has_3d = true;
    d.checks_passed = j.value("checks_passed", false);
    d.check_reason = j.value("check_reason", "");
    d.measured_length_m = j.value("measured_length_m", 0.0);
    d.bit_ends_at_hand = j.value("bit_ends_at_hand", false);
    d.tip_in_camera = ReadVec<3>(j, "tip_in_camera", file, line);
    d.axis_in_camera = ReadVec<3>(j, "axis_in_camera", file, line);
  }
  if (j.contains("hand_from_tip")) {
    const auto m = ReadVec<16>(j, "hand_from_tip", file, line);
    Eigen::Matrix4d t;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) t(r, c) = m(4 * r + c);
    d.hand_from_tip = Rigid3::FromMatrix(t);
  }
  if (j.contains("times_ms")) d.times.total = j.at("times_ms").value("total", 0.0);
  return d;
}

void WriteDetections(const std::filesystem::path& path, const std::vector<Detection>& detections) {
  WriteJsonLines(path, detections, DetectionToJson);
}

std::vector<Detection> ReadDetections(const std::filesystem::path& path) {
  return ReadJsonLines<Detection>(path, DetectionFromJson);
}

}  // namespace toolframe::stereo_tip
