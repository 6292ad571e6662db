// The arm models of the control runtime (docs/control.md): the palm's pose and Jacobian from the
// joint positions. Eigen only: a robot controller links this without OpenCV, PCL or Ceres.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace toolframe::control {

// A pose as a rotation matrix and a translation (the runtime's hot path avoids quaternion
// round trips): x_in_a = rotation * x_in_b + translation for a pose named a_from_b.
struct Pose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return rotation * x + translation; }
  Pose operator*(const Pose& b) const {
    return {rotation * b.rotation, rotation * b.translation + translation};
  }
  Pose Inverse() const { return {rotation.transpose(), -(rotation.transpose() * translation)}; }
};

// 6 x n: rows 0-2 the linear velocity of a point, rows 3-5 the angular velocity, both in the base
// frame, per unit joint velocity.
using Jacobian = Eigen::Matrix<double, 6, Eigen::Dynamic>;

struct JointLimits {
  Eigen::VectorXd lower, upper;  // rad (revolute) or m (prismatic)
  Eigen::VectorXd velocity;      // |q_dot| bound per joint, rad/s or m/s
};

// What a controller needs of an arm. Adapters: SerialArm (below, Eigen only), a URDF through
// KDL and MuJoCo models live outside this module.
class ArmModel {
 public:
  virtual ~ArmModel() = default;
  virtual int dof() const = 0;
  virtual const JointLimits& limits() const = 0;
  // The palm (flange, hand) frame in the base frame.
  virtual Pose BaseFromPalm(const Eigen::VectorXd& q) const = 0;
  // The palm origin's Jacobian.
  virtual Jacobian PalmJacobian(const Eigen::VectorXd& q) const = 0;
  // The Jacobian of a point fixed to link `link` (0-based: the link moved by joint `link`), given
  // in the base frame at configuration q; only joints 0..link contribute. For collision
  // avoidance between the arm's bodies and obstacles (paper 4 eq. 7).
  virtual Jacobian PointJacobian(const Eigen::VectorXd& q, int link,
                                 const Eigen::Vector3d& point_in_base) const = 0;
  // The origin of each link frame in the base frame (dof() entries), for placing collision bodies.
  virtual std::vector<Pose> BaseFromLinks(const Eigen::VectorXd& q) const = 0;
};

// One joint of a serial chain, URDF-style: the joint frame in its parent link's frame at q = 0,
// then a rotation about (revolute) or a translation along (prismatic) `axis` in the joint frame.
struct ChainJoint {
  std::string name;
  Pose parent_from_joint;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit, joint frame
  bool prismatic = false;
  double lower = -3.14159265358979323846, upper = 3.14159265358979323846, velocity = 1.0;
};

// A serial chain of revolute/prismatic joints, the palm fixed to the last link.
class SerialArm final : public ArmModel {
 public:
  SerialArm(std::vector<ChainJoint> joints, const Pose& last_link_from_palm);
  int dof() const override { return static_cast<int>(joints_.size()); }
  const JointLimits& limits() const override { return limits_; }
  Pose BaseFromPalm(const Eigen::VectorXd& q) const override;
  Jacobian PalmJacobian(const Eigen::VectorXd& q) const override;
  Jacobian PointJacobian(const Eigen::VectorXd& q, int link,
                         const Eigen::Vector3d& point_in_base) const override;
  std::vector<Pose> BaseFromLinks(const Eigen::VectorXd& q) const override;
  const std::vector<ChainJoint>& joints() const { return joints_; }
  const Pose& last_link_from_palm() const { return last_link_from_palm_; }

 private:
  // Link frames (after each joint's motion) into `links`; the palm's pose returned.
  Pose Forward(const Eigen::VectorXd& q, std::vector<Pose>* links) const;
  std::vector<ChainJoint> joints_;
  Pose last_link_from_palm_;
  JointLimits limits_;
};

// The standard Denavit-Hartenberg row of one revolute joint: T = Rz(theta) Tz(d) Tx(a) Rx(alpha).
struct DhRow {
  double a_m, alpha_rad, d_m, theta_offset_rad;
};
// A revolute chain from standard DH rows (joint i turns about the z axis of frame i - 1), the palm
// at the last frame; limits per joint.
SerialArm ArmFromDh(const std::vector<DhRow>& rows, const std::vector<double>& lower,
                    const std::vector<double>& upper, const std::vector<double>& velocity);

// The KUKA LWR 4+ (7 DOF, the arm class of paper 3's robot), from its published DH parameters
// and its data sheet's axis ranges and speeds (docs/control.md).
SerialArm KukaLwr4();

}  // namespace toolframe::control
