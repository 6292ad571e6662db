// `toolframe sim flip` (issue 9; paper 3 sec. III-A, eqs. 1-3 and Fig. 7; docs/tactile.md): the
// LWR 4+ carries the 12-taxel curved fingertip and flips a hinged flap (a tool's head held still
// by the other hand). Phase 1 approaches, phase 2 makes and keeps the contact (0.5 N at the pad's
// centre, the tactile servo of eq. 1), phase 3 pushes the flap about its hinge by a feed-forward
// along the pad's normal while the tactile servo keeps the force and the contact and the visual
// servo of eq. 3 rolls the fingertip so that its normal follows the flap's. The flap's normal
// comes from a model of `toolframe flap`'s tracker (measured accuracy, blind when edge-on, then
// predicted by Rodrigues' formula from the Kalman angle of eqs. 4-6).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace toolframe::sim {

// What rolls the fingertip about its axis during the flip: eq. 3 (the paper), the tactile
// servo's own roll (eq. 1's w_z from the contact's x), or nothing (the ablation).
enum class FlipRoll { kVision, kTactile, kNone };
const char* FlipRollName(FlipRoll roll);

struct FlipOptions {
  std::filesystem::path robots_dir;
  std::uint64_t seed = 1;  // the flap (size, mass, hinge, friction), its pose, noise
  FlipRoll roll = FlipRoll::kVision;
  // Phase 2 rolls the contact to the pad's centre (paper 3 sec. IV); false: it keeps the start's
  // misalignment (10-25 deg), which eq. 3 then removes in phase 3 (Fig. 7's convergence).
  bool centre_before = true;
  double target_force_n = 0.5;  // paper 3 sec. IV
  double push_speed = 0.006;    // the feed-forward along the pad's normal, m/s
  double goal_deg = 80.0;       // the flip ends when the flap has turned this far
  double hold_s = 4.0;          // phase 2
  double time_limit_s = 60.0;   // phase 3
  // Eq. 1's PID gains (P only; the servo commands velocities): the contact's x to the roll
  // (rad/s per m), its z to the tilt (rad/s per m), the normal force (m/s per N); eq. 3's k_Pv.
  double kp_roll = 100.0, kp_tilt = 20.0, kp_force = 0.005, kp_vision = 3.0;
  double max_roll_rate = 0.3;  // eq. 3's roll, rad/s at most
  // toolframe's addition (off: the paper's eq. 3 is P only and lags the flap by theta_dot / k_Pv):
  // the flap's rate from eq. 6 added to the roll about the estimated hinge axis.
  bool rate_feedforward = false;
  // The tracker model: 30 Hz, one frame late, this noise face-on (growing as 1/cos toward
  // edge-on), blind within edge_on_deg of edge-on.
  double camera_hz = 30.0, normal_noise_deg = 1.0, edge_on_deg = 8.0;
};

struct FlipSample {
  double time_s;  // since phase 3 began (negative before)
  int phase;
  double flap_deg;            // the hinge's angle (truth)
  double force_n;             // the normal force (truth)
  double measured_n;          // |sum f_i n_i| from the taxels
  double contact_mm;          // the contact's distance from the pad's centre on the skin (truth)
  double alignment_deg;       // angle between the pad's normal and the flap's (truth)
  double dot;                 // n . n_f, both true (1: aligned)
  double estimate_error_deg;  // the tracker's n_f against the truth
  bool visible;               // the flap seen by the camera this frame
  int active_taxels;
};

struct FlipResult {
  // The drawn flap.
  double radius_m = 0;  // hinge to contact (|L2|)
  double length_m = 0, width_m = 0, mass_kg = 0, friction_nm = 0, damping = 0;
  double start_misalignment_deg = 0, edge_on_at_deg = 0;
  bool contact_made = false;
  double hold_force_error_n = 0;  // mean |F - F*| over phase 2's last second
  double hold_contact_mm = 0;     // mean contact error over phase 2's last second
  bool reached_goal = false;
  double flip_s = 0;  // phase 3's length
  double final_flap_deg = 0;
  int lost_cycles = 0;  // phase-3 control cycles with no taxel above the threshold
  double contact_mean_mm = 0, contact_p95_mm = 0, contact_max_mm = 0;  // phase 3, truth
  double force_mean_n = 0, force_min_n = 0, force_max_n = 0;           // phase 3, truth
  double alignment_start_deg = 0;                                      // at phase 3's start
  double align_s = -1;  // from phase 3's start until it stays below 5 deg; -1 never
  double alignment_mean_deg = 0, alignment_p95_deg = 0, alignment_max_deg = 0;  // after align_s
  double blind_alignment_max_deg = 0;  // while the camera was blind (0: never blind)
  double blind_s = 0;
  double estimate_error_max_deg = 0;  // the tracker's n_f, phase 3
  std::vector<FlipSample> trace;      // every 5th control cycle (50 Hz)
};

// Throws std::invalid_argument for bad options, InputError when the model cannot be loaded.
FlipResult RunFlip(const FlipOptions& options);

}  // namespace toolframe::sim
