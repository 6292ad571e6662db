#include "toolframe/sim/pencil.h"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "toolframe/control/tactile_map.h"
#include "toolframe/sim/scene.h"

namespace toolframe::sim {
namespace {

constexpr double kPencilLength = 0.15;  // m, hand to tip
constexpr double kGripStiffness = 800;  // N/m: the pencil's give in the grasp, along its axis
constexpr double kGripForce = 2.0;      // N, the fingers' squeeze
constexpr double kSensorNoise = 0.02;   // N per reading (FSR noise)
constexpr double kSensorOffset = 0.05;  // N, an FSR's reading at rest
constexpr double kPencilMass = 0.05;    // kg

// The gripper's sensors (paper 1 Fig. 13): two pads, each a 2 x 2 array of 8 mm square force
// sensors at 10 mm pitch. The pencil crosses each pad along a line (its angle and offset in the
// grasp unknown to the controller) and loads it with a line load: the squeeze spread evenly, plus
// the tip force's lever, a load varying linearly along the contact (opposite on the two pads: the
// moment the fingers resist) and a share of it as extra squeeze (the wedge of a tilted pencil).
// Each sensor reads the load on the part of the line inside it: linear in the tip force, as paper
// 1 argues; sensors the line misses read their offset and noise only.
struct Grasp {
  double angle[2], offset[2];  // per pad: the line's angle from the pad's vertical, and offset
  double lever = 1.0, wedge = 0.3;
};

// The loads on pad k's four sensors for tip force f.
void PadReadings(const Grasp& g, int k, double f, double out[4]) {
  const double length = 0.03;  // the contact line's length across the pad
  const Eigen::Vector2d dir(std::sin(g.angle[k]), std::cos(g.angle[k]));
  const Eigen::Vector2d normal(dir.y(), -dir.x());
  const double sign = k == 0 ? 1.0 : -1.0;
  for (int c = 0; c < 4; ++c) out[c] = 0;
  const int n = 300;
  for (int i = 0; i < n; ++i) {
    const double t = -0.5 * length + length * (i + 0.5) / n;  // along the line
    const Eigen::Vector2d p = g.offset[k] * normal + t * dir;
    const double load = (kGripForce + g.wedge * f) / n + sign * g.lever * f * (t / length) / n;
    for (int c = 0; c < 4; ++c) {
      const Eigen::Vector2d centre((c % 2 ? 0.005 : -0.005), (c / 2 ? 0.005 : -0.005));
      if (std::abs(p.x() - centre.x()) <= 0.004 && std::abs(p.y() - centre.y()) <= 0.004)
        out[c] += std::max(0.0, load);
    }
  }
}

Eigen::VectorXd Readings(const Grasp& g, double f, std::mt19937* rng) {
  std::normal_distribution<double> noise(0.0, kSensorNoise);
  Eigen::VectorXd s(8);
  for (int k = 0; k < 2; ++k) {
    double pad[4];
    PadReadings(g, k, f, pad);
    for (int c = 0; c < 4; ++c) s[4 * k + c] = pad[c] + kSensorOffset + noise(*rng);
  }
  return s;
}

struct PencilScene {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  int hand = -1, pencil = -1, tip = -1, grip_qpos = -1;
  ~PencilScene() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
};

// The force the tip pushes the pencil up into the grasp with: the slide joint's spring beyond the
// pencil's own weight (k q + m g; q the slide, positive up), what the fingers' sensors feel.
double GripLoad(const PencilScene& s) {
  return std::max(
      0.0, kGripStiffness * static_cast<double>(s.d->qpos[s.grip_qpos]) + kPencilMass * 9.81);
}

// The tip's normal force on the surface (the sum over the tip's contacts).
double TipForce(const PencilScene& s) {
  double f = 0;
  for (int k = 0; k < s.d->ncon; ++k) {
    const mjContact& c = s.d->contact[k];
    if (c.geom1 != s.tip && c.geom2 != s.tip) continue;
    mjtNum r[6];
    mj_contactForce(s.m, s.d, k, r);
    f += std::max(0.0, static_cast<double>(r[0]));
  }
  return f;
}

}  // namespace

PencilResult RunPencil(const PencilOptions& o) {
  if (!(o.max_slope_deg >= 0 && o.max_slope_deg < 45) || !(o.stroke_m > 0) || !(o.speed > 0) ||
      !(o.control_hz > 0 && o.control_hz <= 1000) || !(o.max_force_n > 0))
    throw std::invalid_argument(
        "sim pencil: slope in [0, 45) deg, stroke, speed, control rate (<= 1000 Hz) and force "
        "limit > 0");
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  PencilResult r;
  r.slope_deg = (2 * u(rng) - 1) * o.max_slope_deg;
  Grasp g;
  for (int k = 0; k < 2; ++k) {
    g.angle[k] = (2 * u(rng) - 1) * 40.0 * M_PI / 180;
    g.offset[k] = (2 * u(rng) - 1) * 0.009;
  }
  for (int k = 0; k < 2; ++k) {
    double pad[4];
    PadReadings(g, k, 1.0, pad);
    for (double v : pad) r.touched_sensors += v > 0 ? 1 : 0;
  }
  std::mt19937 noise(static_cast<std::uint32_t>(o.seed * 31 + 7));

  // The scene: the hand a mocap body (position-controlled, the action), the pencil on a slide
  // joint along the vertical (the grasp's give), its 0.5 mm tip the only geom touching the
  // surface: a plane at the slope through the origin, with a bump (a cylinder across the stroke
  // standing bump_height out of it) at the stroke's middle.
  const double slope = r.slope_deg * M_PI / 180;
  const double x_bump = 0.5 * o.stroke_m;
  const double bump_r = (o.bump_width_m * o.bump_width_m / 4 + o.bump_height_m * o.bump_height_m) /
                        (2 * o.bump_height_m);
  const Eigen::Vector3d n(-std::sin(slope), 0, std::cos(slope));  // the plane's normal
  const Eigen::Vector3d on_plane(x_bump, 0, std::tan(slope) * x_bump);
  const Eigen::Vector3d bump_c = on_plane + (o.bump_height_m - bump_r) * n;
  const double z0 = kPencilLength + 0.01;
  const std::string xml =
      "<mujoco><compiler angle=\"radian\"/><option timestep=\"0.001\" gravity=\"0 0 -9.81\"/>"
      "<worldbody>"
      "<geom name=\"surface\" type=\"box\" size=\"0.4 0.1 0.02\" pos=\"" +
      XmlVector(Eigen::Vector3d(0, 0, 0) - 0.02 * n) + "\" euler=\"0 " + XmlNumber(-slope) +
      " 0\" friction=\"0.1 0.005 0.0001\"/>"
      "<geom name=\"bump\" type=\"cylinder\" size=\"" +
      XmlNumber(bump_r) + " 0.1\" pos=\"" + XmlVector(bump_c) +
      "\" euler=\"1.5707963268 0 0\" friction=\"0.1 0.005 0.0001\"/>"
      "<body name=\"hand\" mocap=\"true\" pos=\"0 0 " +
      XmlNumber(z0) +
      "\"><geom type=\"box\" size=\"0.015 0.02 0.01\" contype=\"0\" conaffinity=\"0\"/>"
      "<body name=\"pencil\"><joint name=\"grip\" type=\"slide\" axis=\"0 0 1\" stiffness=\"" +
      XmlNumber(kGripStiffness) + "\" damping=\"8\"/><inertial pos=\"0 0 -0.07\" mass=\"" +
      XmlNumber(kPencilMass) +
      "\" diaginertia=\"1e-4 1e-4 "
      "5e-7\"/><geom type=\"capsule\" fromto=\"0 0 0 0 0 -0.14\" size=\"0.004\" contype=\"0\" "
      "conaffinity=\"0\"/><geom name=\"tip\" type=\"sphere\" pos=\"0 0 -0.15\" size=\"0.0005\" "
      "friction=\"0.1 0.005 0.0001\" solref=\"0.01 1\"/></body></body></worldbody></mujoco>";
  PencilScene s;
  s.m = LoadModelFromXml(xml, "sim pencil's scene");
  s.d = mj_makeData(s.m);
  s.hand = s.m->body_mocapid[mj_name2id(s.m, mjOBJ_BODY, "hand")];
  s.pencil = mj_name2id(s.m, mjOBJ_BODY, "pencil");
  s.tip = mj_name2id(s.m, mjOBJ_GEOM, "tip");
  s.grip_qpos = s.m->jnt_qposadr[mj_name2id(s.m, mjOBJ_JOINT, "grip")];
  mj_forward(s.m, s.d);
  const double dt = s.m->opt.timestep;
  auto set_hand = [&](double x, double z) {
    s.d->mocap_pos[3 * s.hand] = x;
    s.d->mocap_pos[3 * s.hand + 2] = z;
  };
  // Steps the scene with the hand at (x, z); returns the grasp's load, averaged over the steps
  // (what the sensors integrate over a sample).
  auto step = [&](double x, double z, int steps) {
    double load = 0;
    for (int i = 0; i < steps; ++i) {
      set_hand(x, z);
      mj_step(s.m, s.d);
      load += GripLoad(s);
    }
    return load / steps;
  };
  // 1. Down at 5 mm/s until the tip touches (paper 1: "near the surface").
  double z = z0;
  double f = step(0, z, 1000);  // 1 s: the pencil settles on its spring
  while (f < 0.05 && z > z0 - 0.05) {
    z -= 0.005 * dt;
    f = step(0, z, 1);
  }
  if (f < 0.05) throw std::runtime_error("sim pencil: the tip never reached the surface");
  // 2. Exploration (paper 1 sec. 5.2): three periods of a sinusoid, 2 mm into the surface +-1.5
  // mm, 60 samples.
  const double centre = z - 0.002;
  Eigen::MatrixXd readings(60, 8), actions(60, 1);
  for (int t = 0; t < 60; ++t) {
    const double zt = centre - 0.0015 * std::sin(2 * M_PI * 3 * t / 60.0);
    f = step(0, zt, 100);  // 0.1 s per sample, the sinusoid's period 2 s
    readings.row(t) = Readings(g, f, &noise).transpose();
    actions(t, 0) = zt;
    r.target_force_n += f / 60;
  }
  r.exploration_readings = readings;
  r.exploration_actions = actions;
  const control::TactileMap map = o.map ? *o.map : control::LearnTactileMap(readings, actions);
  if (map.sensor_mean.size() != readings.cols() || map.jacobian.cols() != actions.cols())
    throw std::invalid_argument(
        "sim pencil: the map is for " + std::to_string(map.sensor_mean.size()) + " readings and " +
        std::to_string(map.jacobian.cols()) + " action(s); the gripper has 8 and 1");
  r.explained = map.eigenvalues[0] / std::max(map.eigenvalues.sum(), 1e-300);
  r.fit_r2 = map.fit_r2;
  // 3. Drawing: the hand moves along x at `speed`; every control step eq. (10) sets its height
  // from the readings alone.
  Eigen::VectorXd a(1);
  a << centre;
  f = step(0, a[0], 200);
  const int per_control = std::max(1, static_cast<int>(std::lround(1.0 / (o.control_hz * dt))));
  const long steps_total = static_cast<long>(std::lround(o.stroke_m / o.speed / dt));
  r.min_force_n = f;
  r.max_force_n = f;
  double sq = 0;
  long n_sq = 0;
  for (long i = 0; i < steps_total; i += per_control) {
    const Eigen::VectorXd sensed = Readings(g, f, &noise);
    if (control::Slipping(map, sensed)) ++r.slip_flags;
    // Eq. (10), the step limited to 1 mm (the arm's own speed limit: 2 cm/s at 20 Hz).
    const Eigen::VectorXd next = control::NextAction(map, a, sensed);
    a[0] += std::clamp(next[0] - a[0], -0.001, 0.001);
    double load = 0;
    for (int k = 0; k < per_control; ++k) {
      const double x = o.speed * (i + k) * dt;
      set_hand(x, a[0]);
      mj_step(s.m, s.d);
      // The truth: the grasp's load (the tip's force through the pencil) every step.
      const double now = GripLoad(s);
      load += now / per_control;
      r.min_force_n = std::min(r.min_force_n, now);
      r.max_force_n = std::max(r.max_force_n, now);
      sq += (now - r.target_force_n) * (now - r.target_force_n);
      ++n_sq;
      if (TipForce(s) > 0) r.touching_steps++;
      r.steps++;
    }
    f = load;
    // The surface under the tip: a ray down from above it (the pencil and hand excluded).
    const mjtNum* tip = s.d->geom_xpos + 3 * s.tip;
    mjtNum from[3] = {tip[0], tip[1], tip[2] + 0.05}, down[3] = {0, 0, -1};
    int hit = -1;
    const double dist = mj_ray(s.m, s.d, from, down, nullptr, 1, s.pencil, &hit);
    r.trace.push_back({tip[0], a[0], dist >= 0 ? from[2] - dist : std::nan(""), f,
                       control::TactileState(map, sensed)[0]});
  }
  r.force_rms_error_n = n_sq ? std::sqrt(sq / static_cast<double>(n_sq)) : 0;
  r.contact_kept = r.min_force_n > 0;  // the pencil still pushed into the grasp: on the paper
  r.within_limit = r.max_force_n < o.max_force_n;
  return r;
}

}  // namespace toolframe::sim
