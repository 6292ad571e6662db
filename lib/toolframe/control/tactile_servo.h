// Tactile servoing primitives (paper 4 sec. 3.3, eqs. 13-15; paper 3 sec. III-A, eqs. 1-2): PID on
// each tactile feature error, a fixed inverted sensor Jacobian to a sensor-frame twist, the task
// projector, an external guidance twist, and the adjoint to the base frame, as a task for the
// prioritised solver. Eigen only: a controller links this beside the arm model
// (docs/tactile.md).
#pragma once

#include <Eigen/Core>

#include "toolframe/control/arm.h"
#include "toolframe/control/prioritized.h"

namespace toolframe::control {

// A twist [v; w]: linear velocity of the frame's origin, then angular velocity.
using Twist = Eigen::Matrix<double, 6, 1>;

// An angle difference modulo pi in (-pi/2, pi/2] (paper 4: an edge's orientation has no sign).
double WrapHalfPi(double angle_rad);

// Eq. (15): the flat array's inverted sensor Jacobian, 6 x 4, from [dx, dy, df, dalpha] to the
// sensor twist. Sensor frame O_s: origin at the array's centre, x along its columns, y along its
// rows, z the surface normal pointing toward the object. Signs (docs/tactile.md): a contact at +x
// (dx = x - x* > 0) is brought back by sliding along +x and by rolling about +y; one at +y by
// sliding along +y and rolling about -x (eq. 15 prints +1 for both rolls; with z toward the object
// only -1 moves the contact back, which the test RollingMovesTheContactTowardTheCentre checks on a
// sphere); a force below the target (df = f* - f > 0) by moving along +z; an edge at alpha > alpha*
// by turning about +z.
Eigen::Matrix<double, 6, 4> FlatArrayInverseJacobian();

// Paper 3 eq. (1): the curved fingertip's, 6 x 6, from [dx, dz, dfx, dfy, dfz, dalpha] (the contact
// blob's position error in the fingertip's tangential x-z plane, the 3D force error, the edge
// angle error) as printed.
Eigen::Matrix<double, 6, 6> FingertipInverseJacobian();

// Paper 3 eq. (3): the visual servo's angular velocity in the sensor frame, w = k R_w^s (n x n_f),
// turning the sensor's normal n (base frame) toward the target normal n_f (base frame; both unit):
// its stable point is n = n_f (docs/tactile.md: the text's "orthogonal" cannot be eq. 3's fixed
// point). The linear part is 0, as printed.
Twist AlignNormalTwist(const Pose& base_from_sensor, const Eigen::Vector3d& normal,
                       const Eigen::Vector3d& target_normal, double gain);

// Eq. (14): the adjoint of T_gs = (R, p), mapping a twist in the sensor frame (about its origin) to
// the base frame (about the base origin): [R, p^ R; 0, R].
Eigen::Matrix<double, 6, 6> Adjoint(const Pose& base_from_sensor);

// A discrete PID per feature component (diagonal gains), eq. (13)'s bracket: u = Kp e + Ki sum(e
// dt) + Kd (e(t) - e(t-1)) (the paper's derivative is the difference per cycle, not per second).
// The integral is clamped to +-integral_limit per component (anti-windup; infinite by default).
class Pid {
 public:
  Pid() = default;
  Pid(const Eigen::VectorXd& kp, const Eigen::VectorXd& ki, const Eigen::VectorXd& kd);
  Eigen::VectorXd Step(const Eigen::VectorXd& error, double dt);
  void Reset();
  Eigen::VectorXd integral_limit;  // per component; empty: none

 private:
  Eigen::VectorXd kp_, ki_, kd_, integral_, previous_;
  bool first_ = true;
};

// Eq. (13) and the superposition of Fig. 6: V_s = P J_s^-1 PID(df) + V_ext.
struct TactileServoOptions {
  Eigen::MatrixXd inverse_jacobian = FlatArrayInverseJacobian();                // 6 x m
  Eigen::Matrix<double, 6, 1> projector = Eigen::Matrix<double, 6, 1>::Ones();  // P's diagonal
  Eigen::VectorXd kp, ki, kd;                                                   // m each
};
class TactileServo {
 public:
  explicit TactileServo(const TactileServoOptions& options);
  // The sensor-frame twist for this cycle's feature error (m components; components the caller
  // has no measurement of are 0) and the external guidance twist.
  Twist Step(const Eigen::VectorXd& feature_error, const Twist& external, double dt);
  void Reset() { pid_.Reset(); }

 private:
  TactileServoOptions options_;
  Pid pid_;
};

// The sensor origin's 6 x n Jacobian (base frame): the palm's, its linear part moved to the point
// hand_from_sensor.
Jacobian SensorJacobian(const ArmModel& arm, const Eigen::VectorXd& q,
                        const Pose& hand_from_sensor);

// The sensor frame's twist as a task of the prioritised solver: J is the sensor origin's 6 x n
// Jacobian (the palm's moved to the point hand_from_sensor), velocity = Ad(T_bs) V_s re-expressed
// about the sensor's origin (the solver's Jacobians give a point's linear velocity, so the twist
// is converted from the base origin to the sensor's origin).
Task SensorTwistTask(const ArmModel& arm, const Eigen::VectorXd& q, const Pose& hand_from_sensor,
                     const Twist& twist_in_sensor);

}  // namespace toolframe::control
