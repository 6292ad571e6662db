#include "toolframe/control/tasks.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace toolframe::control {
namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

}  // namespace

Task TipPositionTask(const ToolChain& chain, const Eigen::VectorXd& q,
                     const Eigen::Vector3d& target, double gain, double max_speed) {
  Task t;
  t.name = "tip position";
  t.jacobian = chain.TipPositionJacobian(q);
  Eigen::Vector3d v = gain * (target - chain.BaseFromTip(q).translation);
  if (v.norm() > max_speed) v *= max_speed / v.norm();
  t.velocity = v;
  return t;
}

Task AxisAlignmentTask(const ToolChain& chain, const Eigen::VectorXd& q,
                       const Eigen::Vector3d& axis_in_tip, const Eigen::Vector3d& axis_in_base,
                       double gain) {
  Task t;
  t.name = "axis alignment";
  const Eigen::Vector3d y = chain.BaseFromTip(q).rotation * axis_in_tip.normalized();
  t.jacobian = -Skew(y) * chain.TipJacobian(q).bottomRows<3>();
  // The achievable part of the correction: along the great circle from y to the target, at a
  // rate proportional to the angle (y can only turn, never stretch). Exactly opposite axes give
  // no direction; there the task asks for nothing.
  const Eigen::Vector3d target = axis_in_base.normalized();
  const Eigen::Vector3d tangent = target - y.dot(target) * y;
  const double s = tangent.norm();
  t.velocity = s > 1e-12 ? Eigen::Vector3d(gain * std::atan2(s, y.dot(target)) * tangent / s)
                         : Eigen::Vector3d::Zero();
  return t;
}

Task DistanceTask(const ToolChain& chain, const Eigen::VectorXd& q, const Eigen::Vector3d& goal,
                  double distance, double gain) {
  Task t;
  t.name = "distance";
  const Eigen::Vector3d d = chain.BaseFromTip(q).translation - goal;
  const double r = d.norm();
  if (!(r > 1e-9)) throw std::invalid_argument("DistanceTask: the tip is at the goal");
  t.jacobian = (d / r).transpose() * chain.TipPositionJacobian(q);
  t.velocity = Eigen::VectorXd::Constant(1, gain * (distance - r));
  return t;
}

double JointLimitCost(const Eigen::VectorXd& q, const JointLimits& limits, int p) {
  if (p < 2 || p % 2 != 0) throw std::invalid_argument("JointLimitCost: p must be even, >= 2");
  double h = 0;
  for (Eigen::Index i = 0; i < limits.lower.size(); ++i) {
    const double w = 1.0 / (limits.upper[i] - limits.lower[i]);
    h += w * std::pow(q[i] - 0.5 * (limits.lower[i] + limits.upper[i]), p);
  }
  return h;
}

Eigen::VectorXd JointLimitGradient(const Eigen::VectorXd& q, const JointLimits& limits, int p) {
  if (p < 2 || p % 2 != 0) throw std::invalid_argument("JointLimitGradient: p must be even, >= 2");
  Eigen::VectorXd g(limits.lower.size());
  for (Eigen::Index i = 0; i < g.size(); ++i) {
    const double w = 1.0 / (limits.upper[i] - limits.lower[i]);
    g[i] = p * w * std::pow(q[i] - 0.5 * (limits.lower[i] + limits.upper[i]), p - 1);
  }
  return g;
}

ClosestPair Closest(const Capsule& x, const Capsule& y) {
  // Segment-segment closest points (Ericson, Real-Time Collision Detection, 5.1.9).
  const Eigen::Vector3d d1 = x.b - x.a, d2 = y.b - y.a, r = x.a - y.a;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  constexpr double kTiny = 1e-18;
  if (a <= kTiny && e <= kTiny) {
    s = t = 0;
  } else if (a <= kTiny) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kTiny) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > kTiny ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  ClosestPair out;
  out.p1 = x.a + d1 * s;
  out.p2 = y.a + d2 * t;
  out.distance = (out.p1 - out.p2).norm() - x.radius - y.radius;
  return out;
}

double CollisionCost(const ClosestPair& pair, double d_b, double eta) {
  return pair.distance < d_b ? eta * (pair.distance - d_b) * (pair.distance - d_b) : 0.0;
}

Eigen::VectorXd CollisionGradient(const ClosestPair& pair, const Eigen::MatrixXd& j_p1,
                                  const Eigen::MatrixXd& j_p2, double d_b, double eta) {
  if (j_p1.rows() != 3 || j_p2.rows() != 3 || j_p1.cols() != j_p2.cols())
    throw std::invalid_argument("CollisionGradient: point Jacobians must be 3 x n");
  Eigen::VectorXd g = Eigen::VectorXd::Zero(j_p1.cols());
  const Eigen::Vector3d d = pair.p1 - pair.p2;
  const double len = d.norm();
  if (pair.distance >= d_b || !(len > 1e-12)) return g;
  g = 2 * eta * (pair.distance - d_b) * (j_p1 - j_p2).transpose() * (d / len);
  return g;
}

Eigen::VectorXd ImpedanceTorque(const Eigen::MatrixXd& j, const Eigen::VectorXd& error,
                                const Eigen::VectorXd& velocity, double stiffness, double damping) {
  if (error.size() != j.rows() || velocity.size() != j.rows())
    throw std::invalid_argument("ImpedanceTorque: sizes");
  return j.transpose() * (stiffness * error - damping * velocity);
}

}  // namespace toolframe::control
