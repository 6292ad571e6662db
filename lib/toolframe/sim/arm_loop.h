// Pieces the tactile scenarios share (sim contact, sim edge, sim flip): the arm's start, one
// control cycle's joint velocities for a sensor twist, and trace statistics. Internal to the sim
// library.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "toolframe/control/arm.h"
#include "toolframe/control/tactile_servo.h"

struct mjData_;

namespace toolframe::sim {

// The arm's joint state: the first 7 entries of MuJoCo's qpos and qvel.
void ReadJoints(const mjData_* d, Eigen::VectorXd* q, Eigen::VectorXd* qv);

// The joint servo every scenario runs: the commanded velocities q_dot integrated over dt into the
// position target *q_des, tracked by a PD (400 Nm/rad, 40 Nm s/rad) over MuJoCo's bias forces
// (gravity and Coriolis compensation), written to d->ctrl.
void ServoJoints(const Eigen::VectorXd& q, const Eigen::VectorXd& qv, const Eigen::VectorXd& q_dot,
                 double dt, Eigen::VectorXd* q_des, mjData_* d);

// The start of every tactile scenario: sim reach's start (the palm pointing down).
Eigen::VectorXd TactileStartQ();

// One control cycle's joint velocities: the sensor's twist (its own frame) as the top task, the
// joint limits (eq. 5, p = 4) below it, scaled into the velocity limits.
Eigen::VectorXd CommandTwist(const control::SerialArm& arm, const Eigen::VectorXd& q,
                             const control::Pose& hand_from_sensor, const control::Twist& v);

double Mean(const std::vector<double>& v);  // 0 when empty
double Std(const std::vector<double>& v);   // sample standard deviation; 0 below 2 values

}  // namespace toolframe::sim
