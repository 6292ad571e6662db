// Tool-augmented kinematics (paper 1 sec. 2.1): the tool tip's pose D(q) = D^P(q) T (eq. 2), its
// position Jacobian (eqs. 3-4) and its full 6-D Jacobian, from a tool file's frame; an articulated
// tool's revolute or prismatic joint (the flap of paper 3) adds one column.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "toolframe/control/arm.h"
#include "toolframe/tool/tool_file.h"

namespace toolframe::control {

class ToolChain {
 public:
  // A rigid tool: the tip frame in the palm frame (T of eq. 1).
  ToolChain(const ArmModel& arm, const Pose& palm_from_tip);
  // From a tool file's frame (parent = the palm). With `joint` (an index into tool.joints), the
  // controlled frame is that joint's child frame, moved by the joint's coordinate (the last column
  // of the Jacobians); without, the tool's child frame. Throws std::invalid_argument when the
  // tool is not usable (its quality's reason) or the joint index is out of range.
  ToolChain(const ArmModel& arm, const tool::ToolFrame& tool, std::optional<int> joint = {});

  const ArmModel& arm() const { return *arm_; }
  // The arm's joints plus the tool joint's coordinate, if any.
  int dof() const { return arm_->dof() + (joint_ ? 1 : 0); }
  bool articulated() const { return joint_.has_value(); }
  const Pose& palm_from_tip() const { return palm_from_tip_; }

  // D(q): the tip frame in the base frame; q has dof() entries (the tool joint's last).
  Pose BaseFromTip(const Eigen::VectorXd& q) const;
  // The tip origin's 6 x dof() Jacobian (linear rows = eq. 3's J for the position).
  Jacobian TipJacobian(const Eigen::VectorXd& q) const;
  // Eq. (3)-(4): the tip position's 3 x dof() Jacobian.
  Eigen::Matrix<double, 3, Eigen::Dynamic> TipPositionJacobian(const Eigen::VectorXd& q) const {
    return TipJacobian(q).topRows<3>();
  }

 private:
  struct ToolJoint {
    bool prismatic = false;
    Eigen::Vector3d axis_in_palm, point_in_palm;
  };
  Pose PalmFromTipAt(double joint_coordinate) const;
  const ArmModel* arm_;
  Pose palm_from_tip_;  // at joint coordinate 0
  std::optional<ToolJoint> joint_;
};

// A Pose from the toolkit's Rigid3 (quaternion) and back.
Pose ToPose(const Rigid3& t);
Rigid3 ToRigid3(const Pose& p);

}  // namespace toolframe::control
