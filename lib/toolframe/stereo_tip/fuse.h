// Fusing the per-view hand_from_tip of one grasp (docs/stereo-tip.md, "Fusion"): a robust mean on
// SE(3) for a tool tip whose roll about its axis is not observable. Eigen only.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "toolframe/core/rigid3.h"

namespace toolframe::stereo_tip {

struct FusedTip {
  Rigid3 hand_from_tip;
  std::vector<bool> inlier;  // per input view
  int used = 0, rejected = 0;
  double position_rms_m = 0.0;  // RMS distance of the inliers' tips from the fused tip
  double axis_rms_rad = 0.0;    // RMS angle of the inliers' axes from the fused axis
  // 6x6 (tx, ty, tz, rx, ry, rz) of the fused frame as the tool file states it; nullopt with one
  // inlier. The roll rz is not measured: its variance is that of a uniform angle, pi^2 / 3.
  std::optional<Eigen::Matrix<double, 6, 6>> covariance;
};

struct FuseOptions {
  double min_position_threshold_m = 0.002;  // inliers within max(3 MAD-sigma, this) of the median
  double min_axis_threshold_rad = 0.035;    // and within max(3 MAD-sigma, this) of the mean axis
};

// nullopt for no views. One view: that view (no covariance).
std::optional<FusedTip> FuseViews(const std::vector<Rigid3>& hand_from_tip,
                                  const FuseOptions& options = {});

}  // namespace toolframe::stereo_tip
