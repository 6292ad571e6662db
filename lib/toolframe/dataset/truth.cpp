#include "toolframe/dataset/truth.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "toolframe/core/error.h"
#include "toolframe/core/json.h"

namespace toolframe::dataset {
std::optional<Rigid3> Truth::HandFromTip(const std::string& grasp) const {
  const auto it = grasps.find(grasp);
  if (it != grasps.end()) return it->second;
  return hand_from_tip;
}

const TruthFrame* Truth::FindFrame(const std::string& id) const {
  for (const TruthFrame& f : frames) {
    if (f.id == id) return &f;
  }
  return nullptr;
}

namespace {
// A tip_px object: image role -> [u, v].
std::map<std::string, Eigen::Vector2d> ParseTipPx(const JsonView& px) {
  std::map<std::string, Eigen::Vector2d> out;
  for (const std::string& role : px.Keys()) {
    const std::vector<double> uv = px.At(role).Numbers(2);
    out[role] = {uv[0], uv[1]};
  }
  return out;
}
}  // namespace

Truth ParseTruth(const nlohmann::json& document, const std::string& file) {
  const JsonView root(document, file);
  if (!root.IsObject()) root.Fail("expected a JSON object at the top level");
  const JsonView format = root.At("format");
  if (format.String() != kTruthFormat) {
    format.Fail("unsupported format \"" + format.String() + "\" (expected \"" + kTruthFormat +
                "\")");
  }
  Truth truth;
  if (const auto v = root.Find("hand_from_tip")) truth.hand_from_tip = v->RigidTransform();
  if (const auto grasps = root.Find("grasps")) {
    for (const std::string& id : grasps->Keys()) {
      truth.grasps.emplace(id, grasps->At(id).At("hand_from_tip").RigidTransform());
      if (const auto others = grasps->At(id).Find("other_tips_in_hand")) {
        if (!others->IsArray()) others->Fail("expected an array of [x, y, z] points, metres");
        std::vector<Eigen::Vector3d>& points = truth.other_tips_in_hand[id];
        for (std::size_t k = 0; k < others->Size(); ++k) points.push_back(others->At(k).Vector3());
      }
    }
  }
  if (const auto tip = root.Find("tip")) {
    if (const auto v = tip->Find("length_m")) truth.tip_length_m = v->PositiveNumber();
    if (const auto v = tip->Find("diameter_m")) truth.tip_diameter_m = v->PositiveNumber();
  }
  if (const auto frames = root.Find("frames")) {
    if (!frames->IsArray()) frames->Fail("expected an array of frames");
    for (std::size_t i = 0; i < frames->Size(); ++i) {
      const JsonView f = frames->At(i);
      TruthFrame frame;
      frame.id = f.At("id").NonEmptyString();
      frame.tip_visible = f.At("tip_visible").Bool();
      if (const auto v = f.Find("tip_in_camera")) frame.tip_in_camera = v->Vector3();
      if (const auto v = f.Find("axis_in_camera")) frame.axis_in_camera = v->UnitVector3();
      if (const auto px = f.Find("tip_px")) frame.tip_px = ParseTipPx(*px);
      if (const auto n = f.Find("negative")) frame.negative = n->NonEmptyString();
      if (const auto l = f.Find("label_files")) {
        for (const std::string& role : l->Keys())
          frame.label_files[role] = l->At(role).NonEmptyString();
      }
      if (const auto h = f.Find("hinge")) {
        HingeTruth hinge;
        hinge.axis_in_camera = h->At("axis_in_camera").UnitVector3();
        hinge.point_in_camera = h->At("point_in_camera").Vector3();
        hinge.angle_rad = h->At("angle_rad").Number();
        frame.hinge = hinge;
      }
      if (const auto others = f.Find("other_tips")) {
        if (!others->IsArray()) others->Fail("expected an array of the tool's other tips");
        for (std::size_t k = 0; k < others->Size(); ++k) {
          const JsonView o = others->At(k);
          OtherTipTruth other;
          other.tip_visible = o.At("tip_visible").Bool();
          if (const auto v = o.Find("tip_in_camera")) other.tip_in_camera = v->Vector3();
          if (const auto px = o.Find("tip_px")) other.tip_px = ParseTipPx(*px);
          if (other.tip_visible && other.tip_px.empty())
            o.Fail("an other tip with tip_visible true must give tip_px");
          frame.other_tips.push_back(std::move(other));
        }
      }
      if (const auto v = f.Find("flap_visible")) frame.flap_visible = v->Bool();
      if (const auto v = f.Find("flap_normal_in_camera"))
        frame.flap_normal_in_camera = v->UnitVector3(1e-6);
      if (const auto v = f.Find("l1_m")) frame.l1_m = v->Number();
      if (const auto v = f.Find("l2_m")) frame.l2_m = v->Number();
      if (frame.tip_visible && !frame.tip_in_camera) {
        f.Fail("a frame with tip_visible true must give tip_in_camera");
      }
      truth.frames.push_back(std::move(frame));
    }
  }
  return truth;
}

Truth ReadTruth(const std::filesystem::path& path) {
  return ParseTruth(ReadJsonFile(path), path.string());
}

void CheckTruthAgainst(const Truth& truth, const Manifest& manifest,
                       const std::string& truth_file) {
  std::set<std::string> manifest_ids;
  for (const Frame& f : manifest.frames) manifest_ids.insert(f.id);
  std::set<std::string> seen;
  for (std::size_t i = 0; i < truth.frames.size(); ++i) {
    const std::string pointer = "/frames/" + std::to_string(i) + "/id";
    const std::string& id = truth.frames[i].id;
    if (!manifest_ids.count(id)) {
      throw InputError(truth_file, pointer, "frame id \"" + id + "\" is not in dataset.json");
    }
    if (!seen.insert(id).second)
      throw InputError(truth_file, pointer, "duplicate frame id \"" + id + "\"");
  }
  const std::vector<std::string> used = manifest.GraspIds();
  const std::set<std::string> used_set(used.begin(), used.end());
  for (const auto& [id, unused] : truth.grasps) {
    if (!used_set.count(id)) {
      throw InputError(truth_file, JsonPointerAppend("/grasps", id),
                       "grasp \"" + id + "\" is used by no frame of dataset.json");
    }
  }
}

}  // namespace toolframe::dataset
