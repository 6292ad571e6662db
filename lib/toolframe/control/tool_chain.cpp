#include "toolframe/control/tool_chain.h"

#include <stdexcept>
#include <string>

namespace toolframe::control {

Pose ToPose(const Rigid3& t) { return {t.RotationMatrix(), t.translation}; }
Rigid3 ToRigid3(const Pose& p) { return Rigid3(p.rotation, p.translation); }

ToolChain::ToolChain(const ArmModel& arm, const Pose& palm_from_tip)
    : arm_(&arm), palm_from_tip_(palm_from_tip) {}

ToolChain::ToolChain(const ArmModel& arm, const tool::ToolFrame& tool, std::optional<int> joint)
    : arm_(&arm), palm_from_tip_(ToPose(tool.parent_from_child)) {
  if (!tool.quality.usable)
    throw std::invalid_argument(
        "tool \"" + tool.name + "\" is not usable: " +
        (tool.quality.reason.empty() ? "no reason given" : tool.quality.reason));
  if (joint) {
    if (*joint < 0 || *joint >= static_cast<int>(tool.joints.size()))
      throw std::invalid_argument("tool \"" + tool.name + "\": no joint " + std::to_string(*joint));
    const tool::Joint& j = tool.joints[static_cast<std::size_t>(*joint)];
    joint_ = ToolJoint{j.type == "prismatic", j.axis_in_parent.normalized(), j.point_in_parent_m};
  }
}

Pose ToolChain::PalmFromTipAt(double c) const {
  if (!joint_) return palm_from_tip_;
  // tool::ParentFromJointChild: [R(axis, c) | p - R p] * parent_from_child (revolute), or a shift
  // along the axis (prismatic).
  Pose motion;
  if (joint_->prismatic) {
    motion.translation = joint_->axis_in_palm * c;
  } else {
    motion.rotation = Eigen::AngleAxisd(c, joint_->axis_in_palm).toRotationMatrix();
    motion.translation = joint_->point_in_palm - motion.rotation * joint_->point_in_palm;
  }
  return motion * palm_from_tip_;
}

Pose ToolChain::BaseFromTip(const Eigen::VectorXd& q) const {
  if (q.size() != dof()) throw std::invalid_argument("ToolChain: q has the wrong size");
  const int n = arm_->dof();
  return arm_->BaseFromPalm(q.head(n)) * PalmFromTipAt(joint_ ? q[n] : 0.0);
}

Jacobian ToolChain::TipJacobian(const Eigen::VectorXd& q) const {
  if (q.size() != dof()) throw std::invalid_argument("ToolChain: q has the wrong size");
  const int n = arm_->dof();
  const Eigen::VectorXd qa = q.head(n);
  const Pose base_from_palm = arm_->BaseFromPalm(qa);
  const Pose base_from_tip = base_from_palm * PalmFromTipAt(joint_ ? q[n] : 0.0);
  Jacobian j(6, dof());
  // The tip is a point of the last link: v_tip = v_palm + w x (p_tip - p_palm).
  j.leftCols(n) = arm_->PointJacobian(qa, n - 1, base_from_tip.translation);
  if (joint_) {
    const Eigen::Vector3d k = base_from_palm.rotation * joint_->axis_in_palm;
    if (joint_->prismatic) {
      j.col(n) << k, Eigen::Vector3d::Zero();
    } else {
      const Eigen::Vector3d p = base_from_palm * joint_->point_in_palm;
      j.col(n) << k.cross(base_from_tip.translation - p), k;
    }
  }
  return j;
}

}  // namespace toolframe::control
