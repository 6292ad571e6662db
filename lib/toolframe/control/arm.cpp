#include "toolframe/control/arm.h"

#include <cmath>
#include <stdexcept>
#include <utility>

namespace toolframe::control {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

Eigen::Matrix3d AxisAngle(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis).toRotationMatrix();
}

}  // namespace

SerialArm::SerialArm(std::vector<ChainJoint> joints, const Pose& last_link_from_palm)
    : joints_(std::move(joints)), last_link_from_palm_(last_link_from_palm) {
  if (joints_.empty()) throw std::invalid_argument("SerialArm: no joint");
  const auto n = static_cast<Eigen::Index>(joints_.size());
  limits_.lower.resize(n);
  limits_.upper.resize(n);
  limits_.velocity.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    ChainJoint& j = joints_[static_cast<std::size_t>(i)];
    if (!(j.axis.norm() > 0.5))
      throw std::invalid_argument("SerialArm: joint " + j.name + ": axis");
    j.axis.normalize();
    if (!(j.lower <= j.upper) || !(j.velocity > 0))
      throw std::invalid_argument("SerialArm: joint " + j.name + ": limits");
    limits_.lower[i] = j.lower;
    limits_.upper[i] = j.upper;
    limits_.velocity[i] = j.velocity;
  }
}

Pose SerialArm::Forward(const Eigen::VectorXd& q, std::vector<Pose>* links) const {
  if (q.size() != dof()) throw std::invalid_argument("SerialArm: q has the wrong size");
  Pose base_from_link;
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    const ChainJoint& j = joints_[i];
    const double qi = q[static_cast<Eigen::Index>(i)];
    Pose motion;
    if (j.prismatic)
      motion.translation = j.axis * qi;
    else
      motion.rotation = AxisAngle(j.axis, qi);
    base_from_link = base_from_link * j.parent_from_joint * motion;
    if (links) (*links)[i] = base_from_link;
  }
  return base_from_link * last_link_from_palm_;
}

Pose SerialArm::BaseFromPalm(const Eigen::VectorXd& q) const { return Forward(q, nullptr); }

std::vector<Pose> SerialArm::BaseFromLinks(const Eigen::VectorXd& q) const {
  std::vector<Pose> links(joints_.size());
  Forward(q, &links);
  return links;
}

Jacobian SerialArm::PointJacobian(const Eigen::VectorXd& q, int link,
                                  const Eigen::Vector3d& point_in_base) const {
  if (link < 0 || link >= dof()) throw std::invalid_argument("SerialArm: link out of range");
  std::vector<Pose> links(joints_.size());
  Forward(q, &links);
  Jacobian jac = Jacobian::Zero(6, dof());
  for (int i = 0; i <= link; ++i) {
    // The joint's axis in the base frame: the link frame i is the joint frame after its motion,
    // and the motion keeps the axis.
    const Pose& l = links[static_cast<std::size_t>(i)];
    const Eigen::Vector3d k = l.rotation * joints_[static_cast<std::size_t>(i)].axis;
    if (joints_[static_cast<std::size_t>(i)].prismatic) {
      jac.col(i).head<3>() = k;
    } else {
      jac.col(i).head<3>() = k.cross(point_in_base - l.translation);
      jac.col(i).tail<3>() = k;
    }
  }
  return jac;
}

Jacobian SerialArm::PalmJacobian(const Eigen::VectorXd& q) const {
  return PointJacobian(q, dof() - 1, BaseFromPalm(q).translation);
}

SerialArm ArmFromDh(const std::vector<DhRow>& rows, const std::vector<double>& lower,
                    const std::vector<double>& upper, const std::vector<double>& velocity) {
  if (rows.empty() || lower.size() != rows.size() || upper.size() != rows.size() ||
      velocity.size() != rows.size())
    throw std::invalid_argument("ArmFromDh: one row and one limit per joint");
  // T_i = Rz(theta_i + offset) * [Tz(d) Tx(a) Rx(alpha)]: joint i turns about z of the frame
  // left by the previous row's fixed part; the last fixed part leads to the palm.
  std::vector<ChainJoint> joints;
  Pose fixed;  // the previous row's Tz Tx Rx (identity before the first joint)
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const DhRow& r = rows[i];
    ChainJoint j;
    j.name = "joint" + std::to_string(i + 1);
    j.parent_from_joint = fixed;
    j.parent_from_joint.rotation =
        j.parent_from_joint.rotation * AxisAngle(Eigen::Vector3d::UnitZ(), r.theta_offset_rad);
    j.lower = lower[i];
    j.upper = upper[i];
    j.velocity = velocity[i];
    joints.push_back(j);
    fixed.rotation = AxisAngle(Eigen::Vector3d::UnitX(), r.alpha_rad);
    fixed.translation = Eigen::Vector3d(r.a_m, 0, r.d_m);
  }
  return SerialArm(std::move(joints), fixed);
}

SerialArm KukaLwr4() {
  // DH (standard) of the LWR 4+: a = 0; alpha = +-90 deg; d1 = 0.3105, d3 = 0.4, d5 = 0.39,
  // d7 = 0.078 m (the flange). Ranges +-170 / +-120 deg; speeds 110, 110, 128, 128, 204, 184,
  // 184 deg/s (KUKA's data sheet).
  const double h = kPi / 2;
  const std::vector<DhRow> rows = {{0, h, 0.3105, 0}, {0, -h, 0, 0}, {0, -h, 0.4, 0}, {0, h, 0, 0},
                                   {0, h, 0.39, 0},   {0, -h, 0, 0}, {0, 0, 0.078, 0}};
  std::vector<double> lower, upper, velocity;
  const double range[7] = {170, 120, 170, 120, 170, 120, 170};
  const double speed[7] = {110, 110, 128, 128, 204, 184, 184};
  for (int i = 0; i < 7; ++i) {
    lower.push_back(-range[i] * kDeg);
    upper.push_back(range[i] * kDeg);
    velocity.push_back(speed[i] * kDeg);
  }
  return ArmFromDh(rows, lower, upper, velocity);
}

}  // namespace toolframe::control
