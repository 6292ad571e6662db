#include "toolframe/articulation/records.h"

#include "toolframe/core/error.h"
#include "toolframe/core/json.h"
#include "toolframe/core/json_lines.h"

namespace toolframe::articulation {
namespace {

nlohmann::ordered_json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::ordered_json PlaneJson(const Plane& p) {
  return {{"normal", Vec(p.normal)},
          {"offset_m", p.offset_m},
          {"centroid_m", Vec(p.centroid)},
          {"rms_m", p.rms_m},
          {"inliers", p.inliers},
          {"normal_sigma_deg", p.normal_sigma_rad * 180.0 / 3.14159265358979323846}};
}

}  // namespace

nlohmann::ordered_json FrameRecordToJson(const FrameRecord& r) {
  nlohmann::ordered_json j;
  j["format"] = kFlapRecordFormat;
  j["frame"] = r.frame_id;
  j["grasp"] = r.grasp;
  j["time_s"] = r.time_s;
  j["status"] = r.status == FrameStatus::kOk ? "ok" : "failed";
  j["reason"] = r.reason;
  j["tool_points"] = r.tool_points;
  j["parts"] = r.parts;
  j["histogram"] = {{"bins", r.histogram_bins}, {"counts", r.histogram}};
  if (r.handle_plane) j["handle_plane_in_camera"] = PlaneJson(*r.handle_plane);
  if (r.flap_plane) j["flap_plane_in_camera"] = PlaneJson(*r.flap_plane);
  j["flap_visible"] = r.flap_visible;
  j["flap_parallel"] = r.flap_parallel;
  if (r.flap_visible || r.flap_normal_predicted) {
    j["flap_normal_in_camera"] = Vec(r.flap_normal_in_camera);
    j["flap_normal_predicted"] = r.flap_normal_predicted;
  }
  j["axis_valid"] = r.axis_valid;
  if (r.axis_valid) {
    j["axis_in_hand"] = Vec(r.axis_in_hand);
    j["axis_point_in_hand_m"] = Vec(r.axis_point_in_hand_m);
    j["axis_spread_deg"] = r.axis_spread_deg;
  }
  if (r.theta_measured_rad) j["theta_measured_rad"] = *r.theta_measured_rad;
  j["measurement_used"] = r.measurement_used;
  j["theta_rad"] = r.theta_rad;
  j["theta_causal_rad"] = r.smoothed ? r.theta_causal_rad : r.theta_rad;
  j["smoothed"] = r.smoothed;
  j["theta_sigma_rad"] = r.theta_sigma_rad;
  j["theta_dot_rad_per_s"] = r.theta_dot_rad_per_s;
  if (r.l1_in_hand_m) j["l1_in_hand_m"] = Vec(*r.l1_in_hand_m);
  if (r.l2_in_hand_m) j["l2_in_hand_m"] = Vec(*r.l2_in_hand_m);
  j["times_ms"] = {{"load_crop", r.timings_ms[0]},
                   {"normals", r.timings_ms[1]},
                   {"histogram_segmentation", r.timings_ms[2]},
                   {"planes", r.timings_ms[3]},
                   {"track", r.timings_ms[4]}};
  return j;
}

FrameRecord FrameRecordFromJson(const nlohmann::json& record, const std::string& file,
                                std::size_t line) {
  const JsonView j(record, file, "line " + std::to_string(line) + ": ");
  if (!j.IsObject()) j.Fail("expected a JSON object");
  if (j.At("format").String() != kFlapRecordFormat)
    j.At("format").Fail(std::string("expected \"") + kFlapRecordFormat + "\"");
  FrameRecord r;
  r.frame_id = j.At("frame").NonEmptyString();
  r.grasp = j.At("grasp").String();
  r.time_s = j.At("time_s").Number();
  const std::string status = j.At("status").String();
  if (status != "ok" && status != "failed") j.At("status").Fail("expected \"ok\" or \"failed\"");
  r.status = status == "ok" ? FrameStatus::kOk : FrameStatus::kFailed;
  r.reason = j.At("reason").String();
  r.flap_visible = j.At("flap_visible").Bool();
  r.axis_valid = j.At("axis_valid").Bool();
  if (r.axis_valid) {
    r.axis_in_hand = j.At("axis_in_hand").UnitVector3(1e-6);
    r.axis_point_in_hand_m = j.At("axis_point_in_hand_m").Vector3();
    r.axis_spread_deg = j.At("axis_spread_deg").Number();
  }
  r.theta_rad = j.At("theta_rad").Number();
  r.theta_causal_rad = r.theta_rad;
  if (const auto c = j.Find("theta_causal_rad")) r.theta_causal_rad = c->Number();
  if (const auto c = j.Find("smoothed")) r.smoothed = c->Bool();
  r.theta_sigma_rad = j.At("theta_sigma_rad").Number();
  if (const auto m = j.Find("theta_measured_rad")) r.theta_measured_rad = m->Number();
  if (const auto v = j.Find("l1_in_hand_m")) r.l1_in_hand_m = v->Vector3();
  if (const auto v = j.Find("l2_in_hand_m")) r.l2_in_hand_m = v->Vector3();
  return r;
}

void WriteFrameRecords(const std::filesystem::path& path, const std::vector<FrameRecord>& records) {
  WriteJsonLines(path, records, FrameRecordToJson);
}

std::vector<FrameRecord> ReadFrameRecords(const std::filesystem::path& path) {
  return ReadJsonLines<FrameRecord>(path, FrameRecordFromJson);
}

}  // namespace toolframe::articulation
