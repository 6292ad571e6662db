// `toolframe synth motion-tip`: one camera watching the robot rotate a grasped tool in its hand
// (paper 2, sec. III: the tip is the fastest-moving, roughly convex end), in the recorded-dataset
// layout with truth.json (docs/synth.md).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "toolframe/synth/stereo_tip.h"

namespace toolframe::synth {

struct MotionTipOptions {
  int count = 1;  // robot sequences: one grasp each (0 allowed with demonstrations)
  // Human demonstration sequences after the robot's (paper 2, sec. IV): a human hand moves the
  // tool in a task plane (brushing strokes, after a first second of waving it to draw attention);
  // frames marked "demonstration": true, with no hand pose; truth gives the tip per frame.
  int demonstrations = 0;
  std::uint64_t seed = 1;  // same seed, same bytes
  std::string name;        // the manifest's name; "" = "motion-tip-seed<seed>"
  int frames = 60;         // frames per sequence
  double fps = 30.0;
  // "drill" (procedural, bit as the tip part), "pencil" (procedural, 17 cm, sharpened),
  // "flat-screwdriver" (procedural, a 10 cm shaft) or a workshop-tool mesh: "screwdriver", "file",
  // "allen-key", "machinist-hammer", "rubber-mallet" (held along its longest side; the tip is
  // its farthest point from the hand along that side). Held out from the detector's development
  // (added 2026-12-25): "nut-screwdriver" (mesh) and "flat-brush" (procedural, 25 mm).
  std::string tool = "drill";
  double grasp_range_deg = 13.0;  // grasp rotation about the handle, uniform +-
  int width_px = 640;
  int height_px = 480;
  double focal_px = 550.0;
  double rotation_amplitude_deg = 60.0;  // the wrist's main swing, +- (a second axis swings half)
  // > 0: the camera also moves, orbiting the hand's mean position by up to +- this (yaw) and half
  // of it (pitch), so that the background moves in the image as well (paper 2: "the camera moves
  // around the hand" is the equivalent view of the same estimation problem).
  double camera_orbit_deg = 0.0;
  std::string image_format = "png";
  int jpeg_quality = 95;  // with image_format "jpg", 1..100
  int clutter_min = 2;
  int clutter_max = 6;
  std::filesystem::path assets_dir;  // as StereoTipOptions::assets_dir

  std::string Problem() const;  // "--flag: reason", or ""
};

// As WriteStereoTipDataset, for a mono camera (sensor "camera", files role "image").
SynthSummary WriteMotionTipDataset(const MotionTipOptions& options,
                                   const std::filesystem::path& out_dir);

}  // namespace toolframe::synth
