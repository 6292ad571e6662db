// Ground truth (truth.json, format toolframe.truth/1): read by evaluation only, never by a
// detector.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "toolframe/core/rigid3.h"
#include "toolframe/dataset/manifest.h"

namespace toolframe::dataset {

inline constexpr const char* kTruthFormat = "toolframe.truth/1";

struct HingeTruth {
  Eigen::Vector3d axis_in_camera = Eigen::Vector3d::UnitZ();  // unit
  Eigen::Vector3d point_in_camera = Eigen::Vector3d::Zero();  // metres
  double angle_rad = 0;
};

// Extension (toolframe synth motion-tip): another working end of the tool in a frame (a
// hammer's peen, a mallet's second face), beside the frame's tip.
struct OtherTipTruth {
  bool tip_visible = false;
  std::optional<Eigen::Vector3d> tip_in_camera;   // metres
  std::map<std::string, Eigen::Vector2d> tip_px;  // image role -> pixel
};

struct TruthFrame {
  std::string id;
  bool tip_visible = false;
  std::optional<Eigen::Vector3d> tip_in_camera;   // metres
  std::optional<Eigen::Vector3d> axis_in_camera;  // unit, out of the tip
  std::map<std::string, Eigen::Vector2d> tip_px;  // image role ("left", "right", "image") -> pixel
  std::optional<HingeTruth> hinge;
  // Articulated tools (toolframe synth flap-depth): whether the flap has depth returns (at least
  // 10 % of its face-on area), its unit normal, and the synth's distances: l1_m from the second
  // arm's effector to the hinge line, l2_m from the contact to it along the flap.
  std::optional<bool> flap_visible;
  std::optional<Eigen::Vector3d> flap_normal_in_camera;
  std::optional<double> l1_m, l2_m;
  // Extension (toolframe synth): why a designed negative trial has no visible tip ("no bit", "tip
  // occluded", "tip out of view"); empty otherwise, also when the tip is hidden by chance.
  std::string negative;
  // Extension (toolframe synth): image role -> the 16-bit instance-label PNG, relative to the
  // dataset (docs/synth.md: 0 background, 1 tool body, 2 tip part, 3 hand, 4 target, 5+ clutter).
  std::map<std::string, std::string> label_files;
  // Extension: the tool's other working ends (docs/dataset-format.md, "other_tips").
  std::vector<OtherTipTruth> other_tips;
};

struct Truth {
  std::optional<Rigid3> hand_from_tip;   // one grasp for the whole dataset
  std::map<std::string, Rigid3> grasps;  // per grasp id
  // Extension: per grasp id, the tool's other working ends in the hand frame, metres.
  std::map<std::string, std::vector<Eigen::Vector3d>> other_tips_in_hand;
  std::optional<double> tip_length_m, tip_diameter_m;
  std::vector<TruthFrame> frames;

  // The true hand_from_tip for a grasp id: its own entry, else the dataset-wide one, else nullopt.
  std::optional<Rigid3> HandFromTip(const std::string& grasp) const;
  const TruthFrame* FindFrame(const std::string& id) const;
};

// Throws InputError(file, JSON pointer, reason).
Truth ParseTruth(const nlohmann::json& document, const std::string& file);
Truth ReadTruth(const std::filesystem::path& path);

// Cross-checks truth against its manifest: every truth frame id exists in the manifest (unique),
// every grasp entry names a grasp the manifest uses. Throws InputError(truth file, pointer,
// reason).
void CheckTruthAgainst(const Truth& truth, const Manifest& manifest, const std::string& truth_file);

}  // namespace toolframe::dataset
