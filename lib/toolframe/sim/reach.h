// `toolframe sim reach` (issue 8, docs/sim.md): the LWR 4+ in MuJoCo holds a tool with its TRUE
// grasp; the controller knows only a tool frame (palm_from_tip) and drives the tip to a target
// with the tool's axis held vertical, joint limits avoided and an obstacle sphere near the
// path, by the prioritised solver (strict: avoidance in the null space only, paper 4 Fig. 1 left)
// or the relaxed scheme (eqs. 8-10, fixed or dynamic beta: Fig. 1 middle and right).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "toolframe/control/arm.h"

namespace toolframe::sim {

enum class AvoidanceMode { kStrict, kRelaxedFixed, kRelaxedDynamic };

struct ReachOptions {
  std::filesystem::path robots_dir;   // holds kuka_lwr4.xml; empty: the source tree's robots/
  control::Pose true_palm_from_tip;   // the plant's grasp
  control::Pose known_palm_from_tip;  // the controller's tool frame
  Eigen::VectorXd q0;                 // start (7)
  Eigen::Vector3d target = Eigen::Vector3d::Zero();  // base frame
  Eigen::Vector3d obstacle_centre = Eigen::Vector3d::Zero();
  double obstacle_radius_m = 0.05;  // 0: no obstacle
  double activation_m = 0.10;       // d_B of eq. (6)
  double clearance_m = 0.03;        // the distance the run must keep (its pass criterion)
  double eta = 20;                  // eq. (6)'s gain
  // A hard guard above the paper's scheme: when a body comes within guard_m of the obstacle's
  // surface, its distance becomes the top-priority task (d_dot = guard_gain (guard_m - d)): the
  // relaxed scheme bends the path but does not bound the clearance (docs/sim.md).
  bool guard = true;
  double guard_m = 0.05, guard_gain = 4.0;
  AvoidanceMode mode = AvoidanceMode::kRelaxedDynamic;
  double beta_max = 1.0;
  double epsilon = 0.01;  // eq. (10)'s margin, m/s
  double duration_s = 12.0;
  double tip_gain = 1.5, axis_gain = 2.0, max_tip_speed = 0.15;
  // The push (paper 1 eq. 6): from push_after_s on (< 0: never), torque control tau = J^T f on
  // top of the bias forces, f = push_stiffness (x_d - x) - damping v with x_d push_depth_m below
  // the target along the bit axis, and a torque holding the axis; a block under the target.
  double push_after_s = -1;
  double standoff_m = 0.02;  // with a push: the approach stops this far above the target
  double push_depth_m = 0.01, push_stiffness = 400, push_damping = 40;
  double axis_stiffness = 30, axis_damping = 3;
};

struct ReachSample {
  double time_s, tip_error_m, clearance_m, beta, limit_margin_rad, axis_error_deg;
  Eigen::Vector3d tip;
};

struct ReachResult {
  std::vector<ReachSample> trace;   // every 10 ms
  double final_tip_error_m = 0;     // the TRUE tip to the target at the end
  double min_clearance_m = 0;       // tool and forearm capsules to the obstacle's surface
  double min_limit_margin_rad = 0;  // the closest any joint came to its range's end (< 0: beyond)
  double time_to_reach_s = -1;      // first time within 5 mm (-1: never)
  double path_length_m = 0;
  double max_axis_error_deg = 0;  // after 1 s
  double push_force_n = 0;        // the block's normal force on the tip at the end (0: no contact)
};

// Runs the scenario; throws InputError when the model cannot be loaded.
ReachResult RunReach(const ReachOptions& options);

// The scenario's default start, target and obstacle (docs/sim.md).
ReachOptions DefaultReach();

// `toolframe sim drill` (paper 1 sec. 4.2): per grasp, the drill held rotated in the hand by up to
// +-max_rotation_deg about an axis across the handle; the controller brings the bit's tip to a
// target on a block's top face with the bit along the face's normal, from a tool frame: the
// nominal grasp (no estimate) or the true one. The error is where the true tip meets the face,
// in the face's plane (the push goes along the controller's bit axis, the block's normal).
// A grasp given from outside (a dataset's truth and a detector's tool file): the plant's true
// tip frame, and the estimate when the detector gave a usable one.
struct DrillGraspFrames {
  std::string grasp;
  control::Pose truth;
  std::optional<control::Pose> estimate;
};
struct DrillOptions {
  std::filesystem::path robots_dir;
  // Empty: `grasps` drawn as described above. Otherwise these grasps, with the estimate as a
  // third controller frame and the nominal one the first grasp's truth turned back to no rotation
  // is unknown: the nominal frame is `nominal` (a dataset's tool prior).
  std::vector<DrillGraspFrames> given;
  control::Pose nominal;
  int grasps = 20;
  std::uint64_t seed = 1;
  double max_rotation_deg = 26;
  double duration_s = 6.0;
};
struct DrillGrasp {
  std::string grasp;
  double rotation_deg = 0;  // drawn grasps: the rotation; given ones: the truth's from nominal
  std::optional<double> estimated_error_m, estimated_axis_error_deg;
  double nominal_error_m = 0, true_error_m = 0;                // in the block's plane
  double nominal_axis_error_deg = 0, true_axis_error_deg = 0;  // the true bit to the normal
  double true_push_force_n = 0, true_tip_height_m = 0;         // the push with the true frame
};
std::vector<DrillGrasp> RunDrill(const DrillOptions& options);

}  // namespace toolframe::sim
