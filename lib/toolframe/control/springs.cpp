#include "toolframe/control/springs.h"

#include <algorithm>
#include <stdexcept>

namespace toolframe::control {

Eigen::Vector3d ReestimateOnRay(const Eigen::Vector3d& x_t, const Eigen::Vector3d& ray_origin,
                                const Eigen::Vector3d& ray_direction) {
  const double n = ray_direction.norm();
  if (!(n > 0)) throw std::invalid_argument("ReestimateOnRay: zero ray direction");
  const Eigen::Vector3d u = ray_direction / n;
  // The ray starts at the camera: points behind it are not seen.
  const double s = std::max(0.0, u.dot(x_t - ray_origin));
  return ray_origin + s * u;
}

Eigen::Matrix<double, 6, 1> SpringWrench(const Eigen::Vector3d& point,
                                         const Eigen::Vector3d& pull) {
  Eigen::Matrix<double, 6, 1> w;
  w << pull, point.cross(pull);
  return w;
}

Eigen::Matrix<double, 6, 1> ToBase(const Eigen::Matrix3d& base_from_hand,
                                   const Eigen::Matrix<double, 6, 1>& wrench) {
  Eigen::Matrix<double, 6, 1> w;
  w << base_from_hand * wrench.head<3>(), base_from_hand * wrench.tail<3>();
  return w;
}

Eigen::VectorXd SpringStep(const Jacobian& j, const Eigen::Matrix<double, 6, 1>& f_tip,
                           const Eigen::Matrix<double, 6, 1>& f_hand, const SpringGains& g) {
  const Eigen::Index n = j.cols();
  if (g.wrist_joints < 0 || g.wrist_joints > n)
    throw std::invalid_argument("SpringStep: wrist_joints out of range");
  const Eigen::VectorXd arm = j.transpose() * (g.tip_arm * f_tip + g.hand_arm * f_hand);
  const Eigen::VectorXd wrist = j.transpose() * (g.tip_wrist * f_tip + g.hand_wrist * f_hand);
  Eigen::VectorXd step = arm;
  step.tail(g.wrist_joints) = wrist.tail(g.wrist_joints);
  return step;
}

}  // namespace toolframe::control
