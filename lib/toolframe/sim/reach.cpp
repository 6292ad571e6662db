#include "toolframe/sim/reach.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <tuple>

#include "toolframe/control/prioritized.h"
#include "toolframe/control/tasks.h"
#include "toolframe/control/tool_chain.h"
#include "toolframe/core/error.h"
#include "toolframe/sim/arm_loop.h"
#include "toolframe/sim/scene.h"

namespace toolframe::sim {
namespace {

using control::Capsule;
using control::Pose;

constexpr double kPi = 3.14159265358979323846;

// The arm's bodies that can meet the obstacle: the upper arm (link 2: shoulder to elbow), the
// forearm (link 4: elbow to wrist), the wrist and tool (link 6: wrist to the tip), with the
// link (0-based) that carries each.
struct Body {
  Capsule capsule;
  int link;
};
std::vector<Body> Bodies(const control::ArmModel& arm, const Eigen::VectorXd& q,
                         const Pose& palm_from_tip) {
  const std::vector<Pose> l = arm.BaseFromLinks(q);
  const Pose palm = arm.BaseFromPalm(q);
  return {{{l[1].translation, l[3].translation, 0.06}, 2},
          {{l[3].translation, l[5].translation, 0.06}, 4},
          {{l[5].translation, palm.translation, 0.05}, 6},
          {{palm.translation, (palm * palm_from_tip).translation, 0.015}, 6}};
}

}  // namespace

ReachOptions DefaultReach() {
  ReachOptions o;
  o.q0.resize(7);
  o.q0 << -0.6, 0.5, 0.0, -1.5, 0.0, 1.14, 0.0;
  o.true_palm_from_tip.translation = Eigen::Vector3d(0, 0, 0.15);
  o.known_palm_from_tip = o.true_palm_from_tip;
  const control::SerialArm arm = control::KukaLwr4();
  const Eigen::Vector3d start = (arm.BaseFromPalm(o.q0) * o.true_palm_from_tip).translation;
  // 43 cm across, the wrist within reach with the tool vertical all the way.
  o.target = start + Eigen::Vector3d(0.25, 0.35, 0.0);
  // Beside the straight line's middle, on the side away from the base: the tool's capsule would
  // pass 5 mm from its surface.
  const Eigen::Vector3d along = (o.target - start).normalized();
  Eigen::Vector3d side = Eigen::Vector3d::UnitZ().cross(along);
  const Eigen::Vector3d middle = 0.5 * (start + o.target);
  if (side.dot(Eigen::Vector3d(middle.x(), middle.y(), 0)) < 0) side = -side;
  o.obstacle_centre = middle + 0.07 * side;
  return o;
}

ReachResult RunReach(const ReachOptions& o) {
  if (o.q0.size() != 7) throw std::invalid_argument("sim reach: q0 must have 7 entries");
  SceneSpec spec;
  spec.robots_dir = o.robots_dir;
  spec.palm_from_tip = o.true_palm_from_tip;
  spec.obstacle_centre = o.obstacle_centre;
  spec.obstacle_radius_m = o.obstacle_radius_m;
  spec.target = o.target;
  if (o.push_after_s >= 0) spec.block_top_z = o.target.z();
  Scene scene(spec);
  mjModel* m = scene.model();
  mjData* d = scene.data();
  for (int i = 0; i < 7; ++i) d->qpos[i] = o.q0[i];
  mj_forward(m, d);

  const control::SerialArm arm = control::KukaLwr4();
  const control::ToolChain chain(arm, o.known_palm_from_tip);
  const control::JointLimits& lim = arm.limits();
  const double dt = m->opt.timestep;
  const int steps = static_cast<int>(std::lround(o.duration_s / dt));
  const int control_every = std::max(1, static_cast<int>(std::lround(0.002 / dt)));
  const double margin = 5 * kPi / 180;  // the command stays this far inside every range
  Eigen::VectorXd q_des = o.q0, q_dot = Eigen::VectorXd::Zero(7);
  ReachResult r;
  r.min_clearance_m = 1e9;
  r.min_limit_margin_rad = 1e9;
  double beta = 0;
  Eigen::Vector3d last_tip = (arm.BaseFromPalm(o.q0) * o.true_palm_from_tip).translation;
  const Capsule obstacle{o.obstacle_centre, o.obstacle_centre, o.obstacle_radius_m};
  for (int step = 0; step <= steps; ++step) {
    Eigen::VectorXd q, qv;
    ReadJoints(d, &q, &qv);
    if (step % control_every == 0) {
      const Eigen::Vector3d approach =
          o.push_after_s >= 0 ? Eigen::Vector3d(o.target + o.standoff_m * Eigen::Vector3d::UnitZ())
                              : o.target;
      control::Task tip = control::TipPositionTask(chain, q, approach, o.tip_gain, o.max_tip_speed);
      const control::Task axis = control::AxisAlignmentTask(chain, q, Eigen::Vector3d::UnitZ(),
                                                            Eigen::Vector3d(0, 0, -1), o.axis_gain);
      // Eq. (7) summed over the arm's bodies against the obstacle (J_p2 = 0: it is fixed).
      Eigen::VectorXd grad_ca = Eigen::VectorXd::Zero(7);
      std::vector<control::Task> guards;
      const std::vector<Body> bodies =
          o.obstacle_radius_m > 0 ? Bodies(arm, q, o.known_palm_from_tip) : std::vector<Body>{};
      for (const Body& b : bodies) {
        const control::ClosestPair pair = control::Closest(b.capsule, obstacle);
        const Eigen::MatrixXd j1 = arm.PointJacobian(q, b.link, pair.p1).topRows<3>();
        grad_ca += control::CollisionGradient(pair, j1, Eigen::MatrixXd::Zero(3, 7), o.activation_m,
                                              o.eta);
        const Eigen::Vector3d u = pair.p1 - pair.p2;
        if (o.guard && pair.distance < o.guard_m && u.norm() > 1e-9) {
          guards.push_back(
              {"guard", (u.normalized().transpose() * j1).eval(),
               Eigen::VectorXd::Constant(1, o.guard_gain * (o.guard_m - pair.distance))});
        }
      }
      const Eigen::VectorXd grad_q = 0.2 * control::JointLimitGradient(q, lim, 4);
      beta = 0;
      if (o.mode != AvoidanceMode::kStrict) {
        // Eq. (8)-(10) on the tip task: x_dot - beta J grad H_ca, beta at most beta_max and,
        // when dynamic, small enough that the goal motion dominates by epsilon.
        const Eigen::VectorXd x_ca = tip.jacobian * grad_ca;
        beta = o.beta_max;
        if (o.mode == AvoidanceMode::kRelaxedDynamic && x_ca.norm() > 0)
          beta = std::clamp((tip.velocity.norm() - o.epsilon) / x_ca.norm(), 0.0, o.beta_max);
        tip.velocity -= beta * x_ca;
      }
      const control::Task gradient{"avoidance", Eigen::MatrixXd::Identity(7, 7),
                                   -(grad_ca + grad_q)};
      std::vector<control::Task> stack = guards;
      stack.insert(stack.end(), {tip, axis, gradient});
      q_dot = control::SolvePrioritized(stack, 7).q_dot;
      control::ClampJointVelocity(&q_dot, lim.velocity);
      // The hard stop: no command past a range's end less the margin.
      for (int i = 0; i < 7; ++i) {
        const double next = q_des[i] + q_dot[i] * dt * control_every;
        if ((next > lim.upper[i] - margin && q_dot[i] > 0) ||
            (next < lim.lower[i] + margin && q_dot[i] < 0))
          q_dot[i] = 0;
      }
    }
    if (o.push_after_s >= 0 && step * dt >= o.push_after_s) {
      // Eq. (6) with impedance: the tool frame's tip pulled push_depth below the target, the
      // bit axis held down; tau = J^T [f; m] on top of the bias forces, a little joint damping.
      const control::Pose tip_pose = chain.BaseFromTip(q);
      const control::Jacobian j = chain.TipJacobian(q);
      const Eigen::Matrix<double, 6, 1> v = j * qv;
      // The set point slides down the bit axis from the approach point at 2 cm/s to push_depth
      // below the target: no step at the switch, so no lateral swing before the bit touches.
      const double travel =
          std::min(0.02 * (step * dt - o.push_after_s), o.standoff_m + o.push_depth_m);
      const Eigen::Vector3d x_d = o.target + (o.standoff_m - travel) * Eigen::Vector3d::UnitZ();
      const Eigen::Vector3d y = tip_pose.rotation.col(2);
      Eigen::Matrix<double, 6, 1> wrench;
      wrench << o.push_stiffness * (x_d - tip_pose.translation) - o.push_damping * v.head<3>(),
          o.axis_stiffness * y.cross(Eigen::Vector3d(0, 0, -1)) - o.axis_damping * v.tail<3>();
      const Eigen::VectorXd tau = j.transpose() * wrench;
      for (int i = 0; i < 7; ++i) d->ctrl[i] = tau[i] - 2.0 * qv[i] + d->qfrc_bias[i];
      q_des = q;
      q_dot.setZero();
    } else {
      ServoJoints(q, qv, q_dot, dt, &q_des, d);
    }
    // The measured outcome, with the TRUE tool.
    const Pose base_from_palm = arm.BaseFromPalm(q);
    const Eigen::Vector3d tip_true = (base_from_palm * o.true_palm_from_tip).translation;
    double clearance = 1e9;
    if (o.obstacle_radius_m > 0) {
      for (const Body& b : Bodies(arm, q, o.true_palm_from_tip))
        clearance = std::min(clearance, control::Closest(b.capsule, obstacle).distance);
    }
    double limit_margin = 1e9;
    for (int i = 0; i < 7; ++i)
      limit_margin = std::min({limit_margin, q[i] - lim.lower[i], lim.upper[i] - q[i]});
    const double error = (tip_true - o.target).norm();
    r.min_clearance_m = std::min(r.min_clearance_m, clearance);
    r.min_limit_margin_rad = std::min(r.min_limit_margin_rad, limit_margin);
    r.path_length_m += (tip_true - last_tip).norm();
    last_tip = tip_true;
    if (r.time_to_reach_s < 0 && error < 0.005) r.time_to_reach_s = step * dt;
    const Eigen::Vector3d z = base_from_palm.rotation * o.true_palm_from_tip.rotation.col(2);
    const double axis_error = std::acos(std::clamp(-z.z(), -1.0, 1.0)) * 180 / kPi;
    if (step * dt >= 1.0) r.max_axis_error_deg = std::max(r.max_axis_error_deg, axis_error);
    if (step % 10 == 0)
      r.trace.push_back({step * dt, error, clearance, beta, limit_margin, axis_error, tip_true});
    r.final_tip_error_m = error;
    if (step < steps) mj_step(m, d);
  }
  // The block's normal force on the tip (frame 0 of each contact is its normal).
  for (int c = 0; c < d->ncon; ++c) {
    mjtNum force[6];
    mj_contactForce(m, d, c, force);
    r.push_force_n += force[0];
  }
  return r;
}

}  // namespace toolframe::sim

namespace toolframe::sim {

std::vector<DrillGrasp> RunDrill(const DrillOptions& options) {
  if (options.given.empty() && (options.grasps < 1 || options.grasps > 1000))
    throw std::invalid_argument("sim drill: --grasps must be in 1..1000");
  ReachOptions base = DefaultReach();
  base.robots_dir = options.robots_dir;
  base.obstacle_radius_m = 0;
  base.duration_s = options.duration_s + 3.0;  // the approach, then 3 s of pushing
  base.push_after_s = options.duration_s;
  // The nominal drill: the bit along the palm's z, its tip 20 cm out; held at the handle, 6 cm out.
  Pose nominal;
  nominal.translation = Eigen::Vector3d(0, 0, 0.20);
  if (!options.given.empty()) nominal = options.nominal;
  const Eigen::Vector3d pivot(0, 0, 0.06);
  const control::SerialArm arm = control::KukaLwr4();
  // The target on the block's top face (normal +z), within reach with the bit vertical.
  const Eigen::Vector3d start = (arm.BaseFromPalm(base.q0) * nominal).translation;
  base.target = start + Eigen::Vector3d(0.12, 0.15, -0.05);
  // Where the true tip meets the face (in its plane) and the true bit's angle to the normal, with
  // the controller given `known`.
  double last_force = 0, last_height = 0;  // of the latest place(): the push's force, tip height
  auto place = [&](const Pose& truth, const Pose& known) {
    ReachOptions o = base;
    o.true_palm_from_tip = truth;
    o.known_palm_from_tip = known;
    const ReachResult res = RunReach(o);
    const Eigen::Vector3d d = res.trace.back().tip - o.target;
    last_force = res.push_force_n;
    last_height = d.z();
    return std::pair<double, double>(Eigen::Vector2d(d.x(), d.y()).norm(),
                                     res.trace.back().axis_error_deg);
  };
  std::vector<DrillGrasp> out;
  auto run = [&](DrillGrasp r, const Pose& truth, const std::optional<Pose>& estimate) {
    std::tie(r.nominal_error_m, r.nominal_axis_error_deg) = place(truth, nominal);
    std::tie(r.true_error_m, r.true_axis_error_deg) = place(truth, truth);
    r.true_push_force_n = last_force;
    r.true_tip_height_m = last_height;
    if (estimate) {
      const auto [e, a] = place(truth, *estimate);
      r.estimated_error_m = e;
      r.estimated_axis_error_deg = a;
    }
    out.push_back(r);
  };
  if (!options.given.empty()) {
    for (const DrillGraspFrames& g : options.given) {
      DrillGrasp r;
      r.grasp = g.grasp;
      const Eigen::AngleAxisd turn(g.truth.rotation * nominal.rotation.transpose());
      r.rotation_deg = turn.angle() * 180 / kPi;
      run(r, g.truth, g.estimate);
    }
    return out;
  }
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int g = 0; g < options.grasps; ++g) {
    DrillGrasp r;
    r.grasp = std::to_string(g);
    r.rotation_deg = u(rng) * options.max_rotation_deg;
    const double heading = u(rng) * kPi;  // the rotation axis across the handle
    const Eigen::Vector3d axis(std::cos(heading), std::sin(heading), 0);
    Pose turn;  // about the axis through the pivot
    turn.rotation = Eigen::AngleAxisd(r.rotation_deg * kPi / 180, axis).toRotationMatrix();
    turn.translation = pivot - turn.rotation * pivot;
    run(r, turn * nominal, std::nullopt);
  }
  return out;
}

}  // namespace toolframe::sim
