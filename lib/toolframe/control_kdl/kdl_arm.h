// An ArmModel from a URDF through KDL (Debian liborocos-kdl-dev, libkdl-parser-dev): the adapter
// for real robots' published descriptions. KDL stays inside kdl_arm.cpp.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "toolframe/control/arm.h"

namespace toolframe::control {

class KdlArm final : public ArmModel {
 public:
  // The chain from `base_link` to `palm_link` of the URDF at `urdf`. Throws InputError (the file,
  // the link, the reason) when the file cannot be parsed, a link is missing, or a joint of the
  // chain has no limits.
  KdlArm(const std::filesystem::path& urdf, const std::string& base_link,
         const std::string& palm_link);
  ~KdlArm() override;
  KdlArm(const KdlArm&) = delete;
  KdlArm& operator=(const KdlArm&) = delete;

  int dof() const override;
  const JointLimits& limits() const override { return limits_; }
  Pose BaseFromPalm(const Eigen::VectorXd& q) const override;
  Jacobian PalmJacobian(const Eigen::VectorXd& q) const override;
  Jacobian PointJacobian(const Eigen::VectorXd& q, int link,
                         const Eigen::Vector3d& point_in_base) const override;
  std::vector<Pose> BaseFromLinks(const Eigen::VectorXd& q) const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  JointLimits limits_;
};

}  // namespace toolframe::control
