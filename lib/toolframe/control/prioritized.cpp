#include "toolframe/control/prioritized.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace toolframe::control {

namespace {

// The damped and the plain pseudo-inverse from one SVD (`exact` may be null).
Eigen::MatrixXd Pseudoinverses(const Eigen::MatrixXd& j, const DampingOptions& options,
                               Eigen::MatrixXd* exact) {
  if (j.size() == 0) {
    if (exact) *exact = Eigen::MatrixXd::Zero(j.cols(), j.rows());
    return Eigen::MatrixXd::Zero(j.cols(), j.rows());
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(j, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& s = svd.singularValues();
  const double largest = s.size() > 0 ? s[0] : 0.0;
  if (!(largest > 0)) {
    if (exact) *exact = Eigen::MatrixXd::Zero(j.cols(), j.rows());
    return Eigen::MatrixXd::Zero(j.cols(), j.rows());
  }
  // The smallest singular value that is not a structural zero.
  const double floor = options.rank_tolerance * largest;
  double smallest = largest;
  for (Eigen::Index i = 0; i < s.size(); ++i) {
    if (s[i] > floor) smallest = std::min(smallest, s[i]);
  }
  double lambda2 = 0;
  if (smallest < options.threshold) {
    const double r = smallest / options.threshold;
    lambda2 = (1 - r * r) * options.max_damping * options.max_damping;
  }
  Eigen::VectorXd inv(s.size());
  for (Eigen::Index i = 0; i < s.size(); ++i)
    inv[i] = s[i] > floor ? s[i] / (s[i] * s[i] + lambda2) : 0.0;
  if (exact) {
    Eigen::VectorXd plain(s.size());
    for (Eigen::Index i = 0; i < s.size(); ++i) plain[i] = s[i] > floor ? 1.0 / s[i] : 0.0;
    *exact = svd.matrixV() * plain.asDiagonal() * svd.matrixU().transpose();
  }
  return svd.matrixV() * inv.asDiagonal() * svd.matrixU().transpose();
}

}  // namespace

Eigen::MatrixXd DampedPseudoInverse(const Eigen::MatrixXd& j, const DampingOptions& options) {
  return Pseudoinverses(j, options, nullptr);
}

PrioritizedResult SolvePrioritized(const std::vector<Task>& tasks, int dof,
                                   const DampingOptions& options) {
  PrioritizedResult out;
  out.q_dot = Eigen::VectorXd::Zero(dof);
  Eigen::MatrixXd null = Eigen::MatrixXd::Identity(dof, dof);  // N_{k-1}
  for (const Task& t : tasks) {
    if (t.jacobian.cols() != dof || t.jacobian.rows() != t.velocity.size())
      throw std::invalid_argument("task \"" + t.name + "\": Jacobian and velocity sizes");
    const Eigen::MatrixXd jn = t.jacobian * null;
    Eigen::MatrixXd jn_exact;
    const Eigen::MatrixXd jn_pinv = Pseudoinverses(jn, options, &jn_exact);
    out.q_dot += null * (jn_pinv * (t.velocity - t.jacobian * out.q_dot));
    // N_k = N_{k-1} - (J_k N_{k-1})^+ (J_k N_{k-1}), with the undamped pseudo-inverse's range:
    // the damped one would leak the next tasks into this one's directions.
    null -= jn_exact * jn;
  }
  for (const Task& t : tasks) out.residuals.push_back((t.velocity - t.jacobian * out.q_dot).norm());
  return out;
}

RelaxedResult SolveRelaxed(const Eigen::MatrixXd& j, const Eigen::VectorXd& x_dot,
                           const Eigen::VectorXd& grad_collision,
                           const Eigen::VectorXd& grad_limits, const RelaxedOptions& options,
                           const DampingOptions& damping) {
  const Eigen::Index n = j.cols();
  if (grad_collision.size() != n || grad_limits.size() != n || x_dot.size() != j.rows())
    throw std::invalid_argument("SolveRelaxed: sizes");
  const Eigen::MatrixXd pinv = DampedPseudoInverse(j, damping);
  const Eigen::MatrixXd null = Eigen::MatrixXd::Identity(n, n) - pinv * j;
  const Eigen::VectorXd x_dot_ca = j * grad_collision;  // eq. (9)
  RelaxedResult out;
  out.beta = options.beta_max;
  if (options.dynamic) {
    const double ca = x_dot_ca.norm();
    out.beta = ca > 0 ? std::clamp((x_dot.norm() - options.epsilon) / ca, 0.0, options.beta_max)
                      : options.beta_max;
  }
  out.q_dot = pinv * (x_dot - out.beta * x_dot_ca) - null * (grad_collision + grad_limits);
  return out;
}

double ClampJointVelocity(Eigen::VectorXd* q_dot, const Eigen::VectorXd& limit) {
  double scale = 1.0;
  for (Eigen::Index i = 0; i < q_dot->size(); ++i) {
    const double a = std::abs((*q_dot)[i]);
    if (a > limit[i]) scale = std::min(scale, limit[i] / a);
  }
  *q_dot *= scale;
  return scale;
}

}  // namespace toolframe::control
