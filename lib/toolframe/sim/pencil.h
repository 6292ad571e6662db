// `toolframe sim pencil` (issue 9; paper 1 sec. 5, Figs. 13-16; docs/tactile.md): a parallel
// gripper with two 2 x 2 force-sensor arrays holds a pencil in an unknown place; the pencil's tip
// touches a surface of unknown slope with a bump. The hand probes up and down (3 periods, 60
// samples), learns the tactile map (PCA, OLS: control::LearnTactileMap), then draws along the
// surface, its height set by eq. (10) from the 8 readings alone.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

#include "toolframe/control/tactile_map.h"

namespace toolframe::sim {

struct PencilOptions {
  std::filesystem::path robots_dir;  // unused (the gripper scene is self-contained); kept uniform
  std::uint64_t seed = 1;            // the pencil's placement, the slope, the sensors' noise
  double max_slope_deg = 15.0;       // the surface's slope, uniform in +-this
  double stroke_m = 0.20;            // the drawing's horizontal length
  double speed = 0.005;              // m/s, horizontal (paper 1: "a few mm/s")
  double control_hz = 20.0;          // eq. (10)'s rate (paper 1 sampled at 2 Hz, moving slower)
  double bump_height_m = 0.003, bump_width_m = 0.02;  // across the stroke's middle
  double max_force_n = 5.0;  // "presses beyond a limit": the tip force must stay below this
  // When given, the stroke runs on this map (e.g. `toolframe tactile learn`'s, from a recorded
  // exploration) instead of the one learnt from this trial's exploration; the exploration still
  // runs (it sets the start and the target force the report compares with).
  std::optional<control::TactileMap> map;
};

struct PencilSample {
  double x_m;          // along the stroke
  double hand_z_m;     // the commanded height (the action)
  double surface_z_m;  // the surface under the tip
  double tip_force_n;  // the force the grasp carries (the tip's, through the pencil), mean
  double state;        // the tactile state x (eq. 8)
};

struct PencilResult {
  double slope_deg = 0;
  int touched_sensors = 0;  // sensors the pencil loads (the others read noise only)
  double explained = 0;     // the first component's share of the variance
  double fit_r2 = 0;
  double target_force_n = 0;  // the mean tip force while exploring (x* = the mean state)
  // While drawing, every simulation step: the force the pencil carries (the grasp's spring).
  double min_force_n = 0, max_force_n = 0, force_rms_error_n = 0;
  bool contact_kept = false;           // that force > 0 at every step of the stroke
  long touching_steps = 0, steps = 0;  // steps with a tip contact in MuJoCo, of all
  bool within_limit = false;           // and below max_force_n
  int slip_flags = 0;                  // control steps the map's slip test fired
  std::vector<PencilSample> trace;     // every control step of the drawing
  // The exploration as recorded: 60 samples of the 8 readings (pad 0's 2 x 2, then pad 1's) and
  // the commanded height, 0.1 s apart.
  Eigen::MatrixXd exploration_readings, exploration_actions;
};

// Throws std::invalid_argument for bad options (and a map of the wrong size), InputError when
// MuJoCo cannot load the scene, std::runtime_error when the tip never reaches the surface.
PencilResult RunPencil(const PencilOptions& options);

}  // namespace toolframe::sim
