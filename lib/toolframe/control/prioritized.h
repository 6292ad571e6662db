// Prioritised resolved-rate control (paper 4 sec. 2, eqs. 2-3): tasks stacked by priority, each
// lower one solved in the null space of all higher ones, with damped pseudo-inverses near
// singularities; and the relaxed collision-avoidance scheme with a dynamic beta (eqs. 8-10).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace toolframe::control {

// One task: x_dot = J q_dot. A joint-space gradient task (joint limits, eq. 5; collisions,
// eq. 7) has J = identity and velocity = -gain * gradient.
struct Task {
  std::string name;
  Eigen::MatrixXd jacobian;  // m x n
  Eigen::VectorXd velocity;  // m: the desired x_dot
};

struct DampingOptions {
  // Singular values below `threshold` are damped, with lambda^2 = (1 - (sigma_min /
  // threshold)^2) * max_damping^2 (Maciejewski and Klein 1988): zero away from singularities, so
  // a regular task is solved exactly.
  double threshold = 0.02;
  double max_damping = 0.05;
  // Singular values below this (relative to the largest) are the task's own rank deficiency (an
  // axis task has no component along the axis): dropped, not damped.
  double rank_tolerance = 1e-9;
};

// J^+ with the damping above: V diag(s / (s^2 + lambda^2)) U^T.
Eigen::MatrixXd DampedPseudoInverse(const Eigen::MatrixXd& j, const DampingOptions& options = {});

struct PrioritizedResult {
  Eigen::VectorXd q_dot;
  // Per task: |x_dot - J q_dot|, what the hierarchy (or the damping) left unachieved.
  std::vector<double> residuals;
};

// The strict hierarchy of Siciliano and Slotine (1991): q_dot_k = q_dot_{k-1} + (J_k N_{k-1})^+
// (x_dot_k - J_k q_dot_{k-1}), N_k the projector onto the null space of J_1..J_k stacked. With
// mutually orthogonal tasks this is eq. (3); otherwise eq. (3) lets a lower task disturb a higher
// one, and this does not (docs/control.md).
PrioritizedResult SolvePrioritized(const std::vector<Task>& tasks, int dof,
                                   const DampingOptions& options = {});

// Eqs. (8)-(10): q_dot = J^+ (x_dot - beta x_dot_ca) - N (grad H_ca + grad H_q), x_dot_ca =
// J grad H_ca (eq. 9), beta the largest value in [0, beta_max] with |x_dot| - epsilon >= beta
// |x_dot_ca| (eq. 10, the dynamic adaptation; `dynamic = false` keeps beta_max).
struct RelaxedOptions {
  double beta_max = 1.0;
  double epsilon = 0.0;  // the margin by which the goal motion dominates, task units/s
  bool dynamic = true;
};
struct RelaxedResult {
  Eigen::VectorXd q_dot;
  double beta = 0;
};
RelaxedResult SolveRelaxed(const Eigen::MatrixXd& j, const Eigen::VectorXd& x_dot,
                           const Eigen::VectorXd& grad_collision,
                           const Eigen::VectorXd& grad_limits, const RelaxedOptions& options = {},
                           const DampingOptions& damping = {});

// Scales q_dot uniformly so that every |q_dot_i| <= limit_i (direction kept); returns the scale.
double ClampJointVelocity(Eigen::VectorXd* q_dot, const Eigen::VectorXd& limit);

}  // namespace toolframe::control
