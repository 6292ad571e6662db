// `toolframe synth stereo-tip`: stereo pairs of a hand holding a drill in front of clutter, in the
// recorded-dataset layout with truth.json (docs/synth.md; paper 1's setting: 170 stereo pairs,
// grasp varying by +-13 degrees).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <string>

namespace toolframe::synth {

struct StereoTipOptions {
  int count = 20;           // trials: one grasp each
  std::uint64_t seed = 1;   // same seed, same bytes (wherever the dataset is written)
  std::string name;         // the manifest's name; "" = "stereo-tip-seed<seed>"
  int views_per_grasp = 1;  // views of each grasp from different hand poses
  double negatives = 0.2;   // share of trials with no visible tip (absent, occluded, out of view)
  double grasp_range_deg = 13.0;  // grasp rotation about the handle: uniform in +-this (<= 30)
  double grasp_jitter_m = 0.002;  // translation jitter of the grasp per axis (uniform +-)
  // Rig: a rectified pinhole pair, or with `raw` an unrectified one: per camera lens distortion
  // (k1 -0.2..-0.05, k2 0..0.1, p1 p2 +-0.001), focal lengths 1 % apart, the right camera turned by
  // up to 0.5 degrees about each axis and offset by up to 2 mm off the baseline.
  bool raw = false;
  int width_px = 640;
  int height_px = 480;
  double focal_px = 600.0;
  double baseline_m = 0.1;
  // The tool: "drill" (procedural; its bit of bit_length_m x bit_diameter_m is the tip part),
  // "screwdriver" (procedural; shaft of bit_length_m x bit_diameter_m), "pencil" (procedural,
  // 17 cm, sharpened), or "mesh": `tool_mesh` scaled by `tool_mesh_scale_to_m`, its tip and axis
  // (out of the tip) given in the mesh frame, metres.
  std::string tool = "drill";
  double bit_length_m = 0.07;
  double bit_diameter_m = 0.006;
  std::filesystem::path tool_mesh;
  double tool_mesh_scale_to_m = 1.0;
  Eigen::Vector3d tip_in_mesh_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_in_mesh = Eigen::Vector3d::UnitX();
  // Image files: "png" (lossless) or "jpg" (quality 95; a tenth of the size with sensor noise).
  std::string image_format = "png";
  int jpeg_quality = 95;  // with image_format "jpg", 1..100
  int clutter_min = 2;
  int clutter_max = 6;
  // Folder with utias-workshop-tools/ (clutter meshes) and opencv-images/ (background photos);
  // empty: the source tree's datasets/third_party (DefaultAssetsDir()).
  std::filesystem::path assets_dir;

  // Why the options are unusable ("--flag: reason"), or "" when fine.
  std::string Problem() const;
};

struct SynthSummary {
  int frames = 0;
  int visible = 0;  // frames with tip_visible
};

// Renders the dataset into `out_dir`, which must not exist or be empty: everything is written into
// a sibling temporary folder first and renamed at the end, so `out_dir` holds a whole dataset or
// nothing. Throws std::invalid_argument for bad options, InputError for an unwritable output, and
// RenderError when no OpenGL context can be made.
SynthSummary WriteStereoTipDataset(const StereoTipOptions& options,
                                   const std::filesystem::path& out_dir);

// datasets/third_party of the source tree the binary was built from.
std::filesystem::path DefaultAssetsDir();

// Labels of the instance image (docs/synth.md).
enum Label : std::uint16_t {
  kLabelBackground = 0,
  kLabelToolBody = 1,
  kLabelTip = 2,  // the drill bit
  kLabelHand = 3,
  kLabelTarget = 4,
  kLabelClutter = 5,  // clutter objects and occluders: 5, 6, ...
};

}  // namespace toolframe::synth
