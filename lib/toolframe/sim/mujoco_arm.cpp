#include "toolframe/sim/mujoco_arm.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

namespace toolframe::sim {
namespace {

control::Pose PoseOf(const mjtNum* pos, const mjtNum* mat) {
  control::Pose p;
  for (int k = 0; k < 9; ++k) p.rotation(k / 3, k % 3) = mat[k];
  p.translation = Eigen::Vector3d(pos[0], pos[1], pos[2]);
  return p;
}

}  // namespace

MujocoArm::MujocoArm(const mjModel_* model, const Eigen::VectorXd& velocity_limits)
    : model_(model), data_(mj_makeData(model)) {
  dof_ = static_cast<int>(velocity_limits.size());
  if (dof_ < 1 || dof_ > model->nq) {
    mj_deleteData(data_);
    throw std::invalid_argument("MujocoArm: one velocity limit per arm joint");
  }
  site_ = mj_name2id(model, mjOBJ_SITE, "flange");
  for (int i = 0; i < dof_; ++i)
    bodies_.push_back(mj_name2id(model, mjOBJ_BODY, ("link" + std::to_string(i + 1)).c_str()));
  if (site_ < 0 || std::find(bodies_.begin(), bodies_.end(), -1) != bodies_.end()) {
    mj_deleteData(data_);
    throw std::invalid_argument("MujocoArm: the model needs a \"flange\" site and bodies link1..");
  }
  limits_.lower.resize(dof_);
  limits_.upper.resize(dof_);
  limits_.velocity = velocity_limits;
  for (int i = 0; i < dof_; ++i) {
    limits_.lower[i] = model->jnt_range[2 * i];
    limits_.upper[i] = model->jnt_range[2 * i + 1];
  }
}

MujocoArm::~MujocoArm() { mj_deleteData(data_); }

void MujocoArm::Set(const Eigen::VectorXd& q) const {
  if (q.size() != dof_) throw std::invalid_argument("MujocoArm: q has the wrong size");
  for (int i = 0; i < dof_; ++i) data_->qpos[i] = q[i];
  mj_kinematics(model_, data_);
  mj_comPos(model_, data_);  // the Jacobians need cdof
}

control::Pose MujocoArm::BaseFromPalm(const Eigen::VectorXd& q) const {
  Set(q);
  return PoseOf(data_->site_xpos + 3 * site_, data_->site_xmat + 9 * site_);
}

std::vector<control::Pose> MujocoArm::BaseFromLinks(const Eigen::VectorXd& q) const {
  Set(q);
  std::vector<control::Pose> out;
  for (const int b : bodies_) out.push_back(PoseOf(data_->xpos + 3 * b, data_->xmat + 9 * b));
  return out;
}

control::Jacobian MujocoArm::PointJacobian(const Eigen::VectorXd& q, int link,
                                           const Eigen::Vector3d& point_in_base) const {
  if (link < 0 || link >= dof_) throw std::invalid_argument("MujocoArm: link out of range");
  Set(q);
  std::vector<mjtNum> jp(3 * static_cast<std::size_t>(model_->nv)),
      jr(3 * static_cast<std::size_t>(model_->nv));
  const mjtNum point[3] = {point_in_base.x(), point_in_base.y(), point_in_base.z()};
  mj_jac(model_, data_, jp.data(), jr.data(), point, bodies_[static_cast<std::size_t>(link)]);
  control::Jacobian j(6, dof_);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < dof_; ++c) {
      j(r, c) = jp[static_cast<std::size_t>(r * model_->nv + c)];
      j(r + 3, c) = jr[static_cast<std::size_t>(r * model_->nv + c)];
    }
  }
  return j;
}

control::Jacobian MujocoArm::PalmJacobian(const Eigen::VectorXd& q) const {
  return PointJacobian(q, dof_ - 1, BaseFromPalm(q).translation);
}

}  // namespace toolframe::sim
