// An ArmModel over a MuJoCo model (the simulations' adapter): the palm is the site "flange", link
// i the body "link<i+1>", hinge joints 0..dof-1. Not thread-safe: it keeps one mjData of its own.
#pragma once

#include <Eigen/Core>

#include "toolframe/control/arm.h"

struct mjModel_;
struct mjData_;

namespace toolframe::sim {

class MujocoArm final : public control::ArmModel {
 public:
  // `model` outlives this; `velocity_limits` (MuJoCo has none) one per joint, rad/s. Throws
  // std::invalid_argument when the model has no "flange" site or "link<i>" bodies.
  MujocoArm(const mjModel_* model, const Eigen::VectorXd& velocity_limits);
  ~MujocoArm() override;
  MujocoArm(const MujocoArm&) = delete;
  MujocoArm& operator=(const MujocoArm&) = delete;

  int dof() const override { return dof_; }
  const control::JointLimits& limits() const override { return limits_; }
  control::Pose BaseFromPalm(const Eigen::VectorXd& q) const override;
  control::Jacobian PalmJacobian(const Eigen::VectorXd& q) const override;
  control::Jacobian PointJacobian(const Eigen::VectorXd& q, int link,
                                  const Eigen::Vector3d& point_in_base) const override;
  std::vector<control::Pose> BaseFromLinks(const Eigen::VectorXd& q) const override;

 private:
  void Set(const Eigen::VectorXd& q) const;
  const mjModel_* model_;
  mjData_* data_;
  int dof_ = 0, site_ = -1;
  std::vector<int> bodies_;
  control::JointLimits limits_;
};

}  // namespace toolframe::sim
