#include "toolframe/sim/servo.h"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "toolframe/control/arm.h"
#include "toolframe/control/prioritized.h"
#include "toolframe/control/springs.h"
#include "toolframe/sim/arm_loop.h"
#include "toolframe/sim/reach.h"
#include "toolframe/sim/scene.h"

namespace toolframe::sim {

ServoResult RunServo(const ServoOptions& o) {
  if (!(o.duration_s > 0) || !(o.pixel_noise >= 0))
    throw std::invalid_argument("sim visual-servo: bad duration or noise");
  const ReachOptions start = DefaultReach();
  control::Pose true_tip = start.true_palm_from_tip;  // 15 cm along the palm's z
  const control::SerialArm arm = control::KukaLwr4();
  const Eigen::Vector3d tip0 = (arm.BaseFromPalm(start.q0) * true_tip).translation;
  // Targets: the tip 16 cm away, the hand 15 cm above it (the tool vertical).
  const Eigen::Vector3d tip_target = tip0 + Eigen::Vector3d(0.05, 0.15, -0.02);
  const Eigen::Vector3d hand_target = tip_target + Eigen::Vector3d(0, 0, 0.15);
  // A camera 0.9 m from the target, looking at it from the side and above (f 600 px, 640x480).
  const Eigen::Vector3d eye = tip_target + Eigen::Vector3d(-0.75, 0.3, 0.4);
  const Eigen::Vector3d fwd = (tip_target - eye).normalized();
  const Eigen::Vector3d right = fwd.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d down = fwd.cross(right);
  Eigen::Matrix3d world_from_camera;
  world_from_camera << right, down, fwd;  // camera x right, y down, z forward
  const double f = 600, cx = 319.5, cy = 239.5;
  auto project = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d c = world_from_camera.transpose() * (p - eye);
    return Eigen::Vector2d(f * c.x() / c.z() + cx, f * c.y() / c.z() + cy);
  };
  const Eigen::Vector2d target_px = project(tip_target);
  // The tool file's tip, off by tool_error_m across the camera's view (its image x at the start):
  // the error a single camera sees fully, the hardest case for the image-space convergence.
  control::Pose known_tip = true_tip;
  known_tip.translation +=
      o.tool_error_m * (arm.BaseFromPalm(start.q0).rotation.transpose() * right);

  SceneSpec spec;
  spec.robots_dir = o.robots_dir;
  spec.palm_from_tip = true_tip;
  spec.target = tip_target;
  Scene scene(spec);
  mjModel* m = scene.model();
  mjData* d = scene.data();
  for (int i = 0; i < 7; ++i) d->qpos[i] = start.q0[i];
  mj_forward(m, d);
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> noise(0.0, o.pixel_noise);
  const double dt = m->opt.timestep;
  const int steps = static_cast<int>(std::lround(o.duration_s / dt));
  control::SpringGains gains;
  gains.tip_arm = 6, gains.hand_arm = 1, gains.tip_wrist = 6, gains.hand_wrist = 1;
  Eigen::VectorXd q_des = start.q0, q_dot = Eigen::VectorXd::Zero(7);
  ServoResult r;
  const Eigen::Vector3d ray_at_target = fwd;
  double sum_px = 0, sum_e = 0, sum_lat = 0, sum_depth = 0;
  int window = 0;
  for (int step = 0; step <= steps; ++step) {
    Eigen::VectorXd q, qv;
    ReadJoints(d, &q, &qv);
    const control::Pose base_from_hand = arm.BaseFromPalm(q);
    const Eigen::Vector3d tip_true = (base_from_hand * true_tip).translation;
    if (step % 2 == 0) {
      const control::Pose hand_from_base = base_from_hand.Inverse();
      Eigen::Vector3d x_v = known_tip.translation;
      if (o.visual) {
        // The detection: the true tip's projection plus noise; its ray into the hand frame.
        const Eigen::Vector2d px = project(tip_true) + Eigen::Vector2d(noise(rng), noise(rng));
        const Eigen::Vector3d ray_c((px.x() - cx) / f, (px.y() - cy) / f, 1.0);
        x_v = control::ReestimateOnRay(known_tip.translation, hand_from_base * eye,
                                       hand_from_base.rotation * (world_from_camera * ray_c));
      }
      // Eqs. (3)-(4): springs tip -> target and hand origin -> its target, hand frame.
      const Eigen::Vector3d x_d = hand_from_base * tip_target, x_o = hand_from_base * hand_target;
      const auto f_t =
          control::ToBase(base_from_hand.rotation, control::SpringWrench(x_v, x_d - x_v));
      const auto f_p = control::ToBase(base_from_hand.rotation,
                                       control::SpringWrench(Eigen::Vector3d::Zero(), x_o));
      q_dot = control::SpringStep(arm.PalmJacobian(q), f_t, f_p, gains);
      control::ClampJointVelocity(&q_dot, arm.limits().velocity);
    }
    ServoJoints(q, qv, q_dot, dt, &q_des, d);
    const double image_error = (project(tip_true) - target_px).norm();
    const Eigen::Vector3d e = tip_true - tip_target;
    if (step * dt >= o.duration_s - 0.5) {
      sum_px += image_error;
      sum_e += e.norm();
      sum_depth += std::abs(e.dot(ray_at_target));
      sum_lat += (e - e.dot(ray_at_target) * ray_at_target).norm();
      ++window;
    }
    if (step % 10 == 0) r.trace.push_back({step * dt, image_error, e.norm()});
    if (step < steps) mj_step(m, d);
  }
  r.final_image_error_px = sum_px / window;
  r.final_error_m = sum_e / window;
  r.final_lateral_error_m = sum_lat / window;
  r.final_depth_error_m = sum_depth / window;
  return r;
}

}  // namespace toolframe::sim
