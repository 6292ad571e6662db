// The task types of the prioritised solver (paper 4 sec. 2 and 2.1; paper 1 eq. 6): each returns
// the Jacobian and the desired velocity for the current configuration.
#pragma once

#include <Eigen/Core>

#include "toolframe/control/arm.h"
#include "toolframe/control/prioritized.h"
#include "toolframe/control/tool_chain.h"

namespace toolframe::control {

// The tip position to `target` (base frame): x_dot = gain (target - p), at most max_speed m/s.
Task TipPositionTask(const ToolChain& chain, const Eigen::VectorXd& q,
                     const Eigen::Vector3d& target, double gain, double max_speed);

// A cylinder grasp's alignment: the tip frame's `axis_in_tip` (unit) along `axis_in_base`
// (unit), the rotation about it free. The task variable is the axis itself (3 rows, rank 2:
// d/dt y = w x y, so J = -[y]x J_w); x_dot turns y toward the target along the great circle at
// gain x the angle between them (rad/s), perpendicular to y, so it is achievable.
Task AxisAlignmentTask(const ToolChain& chain, const Eigen::VectorXd& q,
                       const Eigen::Vector3d& axis_in_tip, const Eigen::Vector3d& axis_in_base,
                       double gain);

// Eq. (4): the tip's distance to `goal`, driven to `distance`: one row, (p - goal)^T / |p - goal|
// J_p (eq. 4's (x - x_goal)^T J divided by the distance: the distance's own Jacobian, so the
// gain is in 1/s).
Task DistanceTask(const ToolChain& chain, const Eigen::VectorXd& q, const Eigen::Vector3d& goal,
                  double distance, double gain);

// Eq. (5): H_q = sum w_i (q_i - q_ref_i)^p, w_i = 1 / (q_max_i - q_min_i), q_ref the range's
// middle; p even (2, 4, ...). Its gradient, arm joints only (size limits.lower.size()).
double JointLimitCost(const Eigen::VectorXd& q, const JointLimits& limits, int p);
Eigen::VectorXd JointLimitGradient(const Eigen::VectorXd& q, const JointLimits& limits, int p);

// A capsule: the segment a-b swept by a sphere of `radius` (a sphere when a == b), base frame.
struct Capsule {
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
  double radius = 0;
};
// The closest points of the two capsules' segments (p1 on x, p2 on y) and the surface distance
// |p1 - p2| - r_x - r_y (negative when they overlap).
struct ClosestPair {
  Eigen::Vector3d p1, p2;
  double distance = 0;
};
ClosestPair Closest(const Capsule& x, const Capsule& y);

// Eqs. (6)-(7): H_ca = eta (d - d_B)^2 for d < d_B, else 0, d the surface distance of the pair;
// the gradient in q, given the Jacobians of the two closest points (J_p2 = 0 for a fixed
// obstacle): 2 eta (d - d_B) (J_p1 - J_p2)^T u, u the unit vector from p2 to p1.
double CollisionCost(const ClosestPair& pair, double d_b, double eta);
Eigen::VectorXd CollisionGradient(const ClosestPair& pair, const Eigen::MatrixXd& j_p1,
                                  const Eigen::MatrixXd& j_p2, double d_b, double eta);

// Eq. (6) of paper 1 with impedance: f = stiffness (x_target - x) - damping x_dot, tau = J^T f;
// the caller adds gravity compensation. J is 3 x n (force only) or 6 x n (force and torque, f 6).
Eigen::VectorXd ImpedanceTorque(const Eigen::MatrixXd& j, const Eigen::VectorXd& error,
                                const Eigen::VectorXd& velocity, double stiffness, double damping);

}  // namespace toolframe::control
