// `toolframe sim visual-servo` (paper 2 sec. VI, docs/sim.md): the tip driven to a target by the
// virtual springs of eqs. (3)-(8), the tip re-estimated on the ray of its noisy image detection
// from a fixed camera, while the tool file's tip is off by `tool_error_m`.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace toolframe::sim {

struct ServoOptions {
  std::filesystem::path robots_dir;
  double tool_error_m = 0.02;  // the tool file's tip, off across the camera's view
  double pixel_noise = 1.5;    // the detection's noise, px (1 sigma per axis)
  bool visual = true;          // false: the springs act on the tool file's tip (feed-forward)
  double duration_s = 10.0;
  std::uint64_t seed = 1;
};

struct ServoSample {
  double time_s, image_error_px, error_m;
};

struct ServoResult {
  std::vector<ServoSample> trace;  // every 10 ms
  double final_image_error_px =
      0;                     // the true tip's projection to the target's, mean of the last 0.5 s
  double final_error_m = 0;  // the true tip to the target, 3D, same window
  double final_lateral_error_m = 0;  // its part across the camera's ray through the target
  double final_depth_error_m = 0;    // its part along that ray (one camera does not see it)
};

ServoResult RunServo(const ServoOptions& options);

}  // namespace toolframe::sim
