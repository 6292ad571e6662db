#include "toolframe/sim/arm_loop.h"

#include <mujoco/mujoco.h>

#include <cmath>

#include "toolframe/control/prioritized.h"
#include "toolframe/control/tasks.h"

namespace toolframe::sim {

void ReadJoints(const mjData_* d, Eigen::VectorXd* q, Eigen::VectorXd* qv) {
  q->resize(7);
  qv->resize(7);
  for (int i = 0; i < 7; ++i) (*q)[i] = d->qpos[i], (*qv)[i] = d->qvel[i];
}

void ServoJoints(const Eigen::VectorXd& q, const Eigen::VectorXd& qv, const Eigen::VectorXd& q_dot,
                 double dt, Eigen::VectorXd* q_des, mjData_* d) {
  const double kp = 400, kd = 40;
  *q_des += q_dot * dt;
  for (int i = 0; i < 7; ++i)
    d->ctrl[i] = kp * ((*q_des)[i] - q[i]) + kd * (q_dot[i] - qv[i]) + d->qfrc_bias[i];
}

Eigen::VectorXd TactileStartQ() {
  Eigen::VectorXd q0(7);
  q0 << -0.6, 0.5, 0.0, -1.5, 0.0, 1.14, 0.0;
  return q0;
}

Eigen::VectorXd CommandTwist(const control::SerialArm& arm, const Eigen::VectorXd& q,
                             const control::Pose& hand_from_sensor, const control::Twist& v) {
  std::vector<control::Task> tasks;
  tasks.push_back(control::SensorTwistTask(arm, q, hand_from_sensor, v));
  tasks.push_back({"joint limits", Eigen::MatrixXd::Identity(7, 7),
                   -0.2 * control::JointLimitGradient(q, arm.limits(), 4)});
  Eigen::VectorXd q_dot = control::SolvePrioritized(tasks, 7).q_dot;
  control::ClampJointVelocity(&q_dot, arm.limits().velocity);
  return q_dot;
}

double Mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0 : s / static_cast<double>(v.size());
}

double Std(const std::vector<double>& v) {
  const double m = Mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return v.size() < 2 ? 0 : std::sqrt(s / static_cast<double>(v.size() - 1));
}

}  // namespace toolframe::sim
