// Virtual-spring visual servoing (paper 2 sec. VI, eqs. 3-8): the tip re-estimated on the ray of
// its image detection, a spring pulling it to its target and one pulling the hand to its own,
// both as wrenches at the hand, mapped to joint steps by the Jacobian transpose, the wrist and
// the arm with their own gains.
#pragma once

#include <Eigen/Core>

#include "toolframe/control/arm.h"

namespace toolframe::control {

// The point of the ray (origin, direction; hand frame) closest to the current tip estimate x_t:
// the visual re-estimate x_v (robust to occlusion and latency: it never leaves the kinematic
// estimate's neighbourhood along the ray).
Eigen::Vector3d ReestimateOnRay(const Eigen::Vector3d& x_t, const Eigen::Vector3d& ray_origin,
                                const Eigen::Vector3d& ray_direction);

// Eqs. (3)-(5): the wrench [force; moment] at the hand's origin, hand frame, of a spring of
// displacement `pull` (target - point) attached at `point`: [pull; point x pull]. (Eq. 5's P, as
// printed, has +a where the cross product has -a; the cross product is the moment.)
Eigen::Matrix<double, 6, 1> SpringWrench(const Eigen::Vector3d& point, const Eigen::Vector3d& pull);

// Eq. (6): a hand-frame wrench in the base frame.
Eigen::Matrix<double, 6, 1> ToBase(const Eigen::Matrix3d& base_from_hand,
                                   const Eigen::Matrix<double, 6, 1>& wrench);

struct SpringGains {
  double tip_arm = 1.0, hand_arm = 1.0;      // sigma_tarm, sigma_parm
  double tip_wrist = 1.0, hand_wrist = 1.0;  // sigma_twrist, sigma_pwrist
  int wrist_joints = 3;                      // the last joints are the wrist (LWR: 3)
};

// Eqs. (7)-(8): delta theta = J^T (sigma_t f_t + sigma_p f_p), J the palm Jacobian (rows: linear,
// angular) and the wrenches in the base frame, with the wrist's and the arm's own gains.
Eigen::VectorXd SpringStep(const Jacobian& palm_jacobian, const Eigen::Matrix<double, 6, 1>& f_tip,
                           const Eigen::Matrix<double, 6, 1>& f_hand, const SpringGains& gains);

}  // namespace toolframe::control
