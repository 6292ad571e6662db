#include "toolframe/motion_tip/records.h"

#include <fstream>
#include <sstream>

#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"
#include "toolframe/core/json.h"
#include "toolframe/core/json_lines.h"

namespace toolframe::motion_tip {
namespace {

double Number(const nlohmann::json& j, const char* key, const std::string& file,
              const std::string& where) {
  if (!j.contains(key) || !j.at(key).is_number())
    throw InputError(file, where + "/" + key, "expected a number");
  return j.at(key).get<double>();
}

}  // namespace

nlohmann::ordered_json DetectionToJson(const Detection& d) {
  nlohmann::ordered_json j;
  j["format"] = kDetectionsFormat;
  j["frame"] = d.frame_id;
  j["grasp"] = d.grasp;
  j["demonstration"] = d.demonstration;
  j["status"] = StatusName(d.status);
  j["reason"] = d.reason;
  if (!d.paired_with.empty()) j["paired_with"] = d.paired_with;
  nlohmann::ordered_json c = nlohmann::ordered_json::array();
  for (const Candidate& k : d.candidates)
    c.push_back({{"px", {k.px.x(), k.px.y()}},
                 {"centre_px", {k.centre_px.x(), k.centre_px.y()}},
                 {"scale_px", k.scale_px},
                 {"response", k.response}});
  j["candidates"] = c;
  j["edges"] = d.edges;
  j["moving_edges"] = d.moving_edges;
  if (d.global_affine.size() == 6) j["global_affine"] = d.global_affine;
  j["times_ms"] = {{"load", d.times.load},           {"edges", d.times.edges},
                   {"motion", d.times.motion},       {"affine", d.times.affine},
                   {"weighting", d.times.weighting}, {"interest", d.times.interest},
                   {"total", d.times.total}};
  return j;
}

Detection DetectionFromJson(const nlohmann::json& j, const std::string& file, std::size_t line) {
  const std::string at = "line " + std::to_string(line) + ": ";
  if (!j.is_object()) throw InputError(file, at + "/", "expected a JSON object");
  if (j.value("format", std::string()) != kDetectionsFormat)
    throw InputError(file, at + "/format", std::string("expected \"") + kDetectionsFormat + "\"");
  Detection d;
  if (!j.contains("frame") || !j.at("frame").is_string())
    throw InputError(file, at + "/frame", "expected the frame id (a string)");
  d.frame_id = j.at("frame").get<std::string>();
  d.grasp = j.value("grasp", std::string());
  d.demonstration = j.value("demonstration", false);
  const std::string status = j.value("status", std::string());
  bool known = false;
  for (Status s : {Status::kFound, Status::kNotFound, Status::kFailed}) {
    if (status == StatusName(s)) {
      d.status = s;
      known = true;
    }
  }
  if (!known) throw InputError(file, at + "/status", "expected found, not found or failed");
  d.reason = j.value("reason", std::string());
  d.paired_with = j.value("paired_with", std::string());
  if (j.contains("candidates")) {
    if (!j.at("candidates").is_array())
      throw InputError(file, at + "/candidates", "expected an array");
    for (std::size_t i = 0; i < j.at("candidates").size(); ++i) {
      const nlohmann::json& c = j.at("candidates").at(i);
      const std::string where = at + "/candidates/" + std::to_string(i);
      if (!c.is_object() || !c.contains("px") || !c.at("px").is_array() || c.at("px").size() != 2 ||
          !c.at("px").at(0).is_number() || !c.at("px").at(1).is_number())
        throw InputError(file, where + "/px", "expected [u, v]");
      Candidate k;
      k.px = {c.at("px").at(0).get<double>(), c.at("px").at(1).get<double>()};
      k.centre_px = k.px;
      if (c.contains("centre_px") && c.at("centre_px").is_array() &&
          c.at("centre_px").size() == 2 && c.at("centre_px").at(0).is_number() &&
          c.at("centre_px").at(1).is_number())
        k.centre_px = {c.at("centre_px").at(0).get<double>(),
                       c.at("centre_px").at(1).get<double>()};
      k.scale_px = Number(c, "scale_px", file, where);
      k.response = Number(c, "response", file, where);
      d.candidates.push_back(k);
    }
  }
  d.edges = j.value("edges", 0);
  d.moving_edges = j.value("moving_edges", 0);
  if (j.contains("times_ms") && j.at("times_ms").is_object())
    d.times.total = j.at("times_ms").value("total", 0.0);
  return d;
}

void WriteDetections(const std::filesystem::path& path, const std::vector<Detection>& detections) {
  WriteJsonLines(path, detections, DetectionToJson);
}

std::vector<Detection> ReadDetections(const std::filesystem::path& path) {
  return ReadJsonLines<Detection>(path, DetectionFromJson);
}

}  // namespace toolframe::motion_tip
