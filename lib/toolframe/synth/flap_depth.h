// `toolframe synth flap-depth`: an RGB-D camera watching a finger flip the flap of a hand-held
// wiper about its hinge (paper 3, sec. III-B): depth images with an RGB-D noise model, the
// contact point and the second arm's effector per frame, the hinge in the truth (docs/synth.md).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "toolframe/synth/random.h"
#include "toolframe/synth/stereo_tip.h"

namespace toolframe::synth {

struct FlapDepthOptions {
  int count = 1;           // sweeps: one grasp each
  std::uint64_t seed = 1;  // same seed, same bytes
  std::string name;        // the manifest's name; "" = "flap-depth-seed<seed>"
  int frames = 60;         // frames per sweep
  double fps = 15.0;
  double angle_start_deg = 0.0;  // flap angle sweep; 0 = the flap continues the handle's plane
  double angle_end_deg = 110.0;
  double handle_length_m = 0.12, handle_width_m = 0.05;
  double flap_length_m = 0.08, flap_width_m = 0.05;
  double grasp_range_deg = 10.0;     // grasp rotation about the handle, uniform +-
  bool noise = true;                 // the RGB-D noise model; false: exact depth
  bool write_pcd = false;            // also an organized cloud (binary PCD) per frame
  std::string image_format = "png";  // colour images: "png" or "jpg" (depth is always PNG)
  int jpeg_quality = 95;             // with image_format "jpg", 1..100
  std::filesystem::path assets_dir;

  std::string Problem() const;  // "--flag: reason", or ""
};

SynthSummary WriteFlapDepthDataset(const FlapDepthOptions& options,
                                   const std::filesystem::path& out_dir);

// The RGB-D depth noise model applied to an exact depth image (metres, 0 = no surface), in place:
// axial noise sigma(z) = 0.0012 + 0.0019 (z - 0.4)^2 m (Nguyen, Izadi, Lovell 2012, Kinect v1),
// quantisation in disparity (f = 580 px, b = 0.075 m, 1/8 px steps), missing returns where the
// surface is seen at more than 75 degrees from its normal (probability rising to 1 at 85), at depth
// edges (> 3 cm jumps, half the pixels) and 0.3 % at random.
void ApplyDepthNoise(int width, int height, double fx_px, double fy_px, double cx_px, double cy_px,
                     std::vector<float>* depth_m, Random& random);

}  // namespace toolframe::synth
