#include "toolframe/control/tactile_servo.h"

#include <cmath>
#include <stdexcept>

namespace toolframe::control {
namespace {

Eigen::Matrix3d Hat(const Eigen::Vector3d& p) {
  Eigen::Matrix3d m;
  m << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
  return m;
}

}  // namespace

double WrapHalfPi(double angle_rad) {
  double a = std::fmod(angle_rad, M_PI);  // (-pi, pi)
  if (a > M_PI / 2) a -= M_PI;
  if (a <= -M_PI / 2) a += M_PI;
  return a;
}

Eigen::Matrix<double, 6, 4> FlatArrayInverseJacobian() {
  Eigen::Matrix<double, 6, 4> j = Eigen::Matrix<double, 6, 4>::Zero();
  j(0, 0) = 1;   // dx -> v_x (sliding)
  j(1, 1) = 1;   // dy -> v_y
  j(2, 2) = 1;   // df -> v_z (toward the object)
  j(3, 1) = -1;  // dy -> w_x (rolling; eq. 15 prints +1, docs/tactile.md)
  j(4, 0) = 1;   // dx -> w_y (rolling)
  j(5, 3) = 1;   // dalpha -> w_z (turning)
  return j;
}

Eigen::Matrix<double, 6, 6> FingertipInverseJacobian() {
  Eigen::Matrix<double, 6, 6> j;
  j << 1, 0, 1, 0, 0, 0,  //
      0, 0, 0, 1, 0, 0,   //
      0, 1, 0, 0, 1, 0,   //
      0, 1, 0, 0, 0, 0,   //
      0, 0, 0, 0, 0, 1,   //
      -1, 0, 0, 0, 0, 0;
  return j;
}

Eigen::Matrix<double, 6, 6> Adjoint(const Pose& base_from_sensor) {
  Eigen::Matrix<double, 6, 6> ad = Eigen::Matrix<double, 6, 6>::Zero();
  const Eigen::Matrix3d& r = base_from_sensor.rotation;
  ad.topLeftCorner<3, 3>() = r;
  ad.topRightCorner<3, 3>() = Hat(base_from_sensor.translation) * r;
  ad.bottomRightCorner<3, 3>() = r;
  return ad;
}

Pid::Pid(const Eigen::VectorXd& kp, const Eigen::VectorXd& ki, const Eigen::VectorXd& kd)
    : kp_(kp), ki_(ki), kd_(kd) {
  if (ki.size() != kp.size() || kd.size() != kp.size())
    throw std::invalid_argument("Pid: kp, ki and kd must have the same size");
  Reset();
}

void Pid::Reset() {
  integral_ = Eigen::VectorXd::Zero(kp_.size());
  previous_ = Eigen::VectorXd::Zero(kp_.size());
  first_ = true;
}

Eigen::VectorXd Pid::Step(const Eigen::VectorXd& error, double dt) {
  if (error.size() != kp_.size())
    throw std::invalid_argument("Pid: the error has " + std::to_string(error.size()) +
                                " components, the gains " + std::to_string(kp_.size()));
  integral_ += error * dt;
  if (integral_limit.size() == integral_.size())
    integral_ = integral_.cwiseMax(-integral_limit).cwiseMin(integral_limit);
  // No derivative kick on the first cycle: there is no previous error yet.
  const Eigen::VectorXd difference =
      first_ ? Eigen::VectorXd::Zero(error.size()).eval() : (error - previous_).eval();
  previous_ = error;
  first_ = false;
  return kp_.cwiseProduct(error) + ki_.cwiseProduct(integral_) + kd_.cwiseProduct(difference);
}

TactileServo::TactileServo(const TactileServoOptions& options) : options_(options) {
  const Eigen::Index m = options.inverse_jacobian.cols();
  if (options.inverse_jacobian.rows() != 6)
    throw std::invalid_argument("TactileServo: the inverse Jacobian must have 6 rows");
  auto gains = [&](const Eigen::VectorXd& k) {
    if (k.size() == 0) return Eigen::VectorXd::Zero(m).eval();
    if (k.size() != m)
      throw std::invalid_argument("TactileServo: " + std::to_string(k.size()) + " gains for " +
                                  std::to_string(m) + " features");
    return k;
  };
  pid_ = Pid(gains(options.kp), gains(options.ki), gains(options.kd));
}

Twist TactileServo::Step(const Eigen::VectorXd& feature_error, const Twist& external, double dt) {
  const Eigen::VectorXd u = pid_.Step(feature_error, dt);
  return options_.projector.cwiseProduct(options_.inverse_jacobian * u) + external;
}

Twist AlignNormalTwist(const Pose& base_from_sensor, const Eigen::Vector3d& normal,
                       const Eigen::Vector3d& target_normal, double gain) {
  Twist v = Twist::Zero();
  v.tail<3>() = gain * base_from_sensor.rotation.transpose() * normal.cross(target_normal);
  return v;
}

Jacobian SensorJacobian(const ArmModel& arm, const Eigen::VectorXd& q,
                        const Pose& hand_from_sensor) {
  const Pose base_from_palm = arm.BaseFromPalm(q);
  const Pose base_from_sensor = base_from_palm * hand_from_sensor;
  const Jacobian palm = arm.PalmJacobian(q);
  Jacobian j = palm;
  // The sensor origin moves with the palm: v_s = v_palm + w x (p_s - p_palm).
  const Eigen::Vector3d lever = base_from_sensor.translation - base_from_palm.translation;
  for (int c = 0; c < j.cols(); ++c) j.block<3, 1>(0, c) += palm.block<3, 1>(3, c).cross(lever);
  return j;
}

Task SensorTwistTask(const ArmModel& arm, const Eigen::VectorXd& q, const Pose& hand_from_sensor,
                     const Twist& twist_in_sensor) {
  const Pose base_from_sensor = arm.BaseFromPalm(q) * hand_from_sensor;
  // Eq. (14): the spatial twist (the velocity of the point at the base origin), then the velocity
  // of the sensor's origin, v_o = v + w x p, which is what a point Jacobian predicts.
  const Twist spatial = Adjoint(base_from_sensor) * twist_in_sensor;
  Twist at_sensor = spatial;
  at_sensor.head<3>() += spatial.tail<3>().cross(base_from_sensor.translation);
  return Task{"sensor-twist", SensorJacobian(arm, q, hand_from_sensor), at_sensor};
}

}  // namespace toolframe::control
