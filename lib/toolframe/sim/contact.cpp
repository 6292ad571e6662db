#include "toolframe/sim/contact.h"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>

#include "toolframe/control/arm.h"
#include "toolframe/control/prioritized.h"
#include "toolframe/control/tactile_servo.h"
#include "toolframe/control/tasks.h"
#include "toolframe/sim/arm_loop.h"
#include "toolframe/sim/scene.h"
#include "toolframe/tactile/array.h"
#include "toolframe/tactile/features.h"

namespace toolframe::sim {
namespace {

const auto& Num = XmlNumber;
const auto& Vec = XmlVector;

// The array at the flange: a flat pad (8.4 cm square, its face 2.5 cm from the flange), drawn
// but not colliding in MuJoCo. The contact is the foam's (FoamContact below), applied to the pad
// as an external wrench: MuJoCo's own soft contact let the pad sink a few micrometres, and any
// sliding (the tracking error of the arm's joint servo) broke it; the first version, 256 tactel
// geoms, chattered the same way and caught on the tiles' edges (docs/tactile.md).
constexpr double kSurface = 0.025;  // flange to the sensing plane, m
// The foam layer: 20 kPa per mm of indentation, damping 1 kPa per mm/s; Coulomb friction 0.3
// (regularised below 1 mm/s).
constexpr double kFoamStiffness = 2e7, kFoamDamping = 1e6, kFriction = 0.3;

// The array's sensing frame in the palm's: its centre kSurface out along the palm's z, axes the
// palm's (z toward the object).
control::Pose HandFromArray() {
  control::Pose p;
  p.translation = Eigen::Vector3d(0, 0, kSurface);
  return p;
}

std::string ArrayXml() {
  return "<body name=\"pad\"><inertial pos=\"0 0 0.01\" mass=\"0.3\" diaginertia=\"0.0002 "
         "0.0002 0.0003\"/><geom name=\"pad\" type=\"box\" pos=\"0 0 " +
         Num(kSurface - 0.0075) +
         "\" size=\"0.042 0.042 0.0075\" contype=\"0\" conaffinity=\"0\" "
         "rgba=\"0.9 0.6 0.2 1\"/></body>";
}

// The object's signed distance (m; negative inside) at a world point.
struct ObjectShape {
  ContactObject kind;
  Eigen::Vector3d centre, axis;  // capsule: segment centre and unit axis; box: centre, x axis
  double radius = 0, half_length = 0;
  Eigen::Vector3d half = Eigen::Vector3d::Zero();  // box
  // The object's surface stiffness relative to the foam's, in series with it (infinite: rigid).
  double relative_stiffness = std::numeric_limits<double>::infinity();
  // A cable (sim edge): the polyline's points; `radius` its thickness. Distance() then uses
  // `near`, the segments near the pad (set by Near()).
  std::vector<Eigen::Vector3d> polyline;
  std::vector<int> near;
  void Near(const Eigen::Vector3d& around, double within) {
    near.clear();
    for (std::size_t i = 0; i + 1 < polyline.size(); ++i)
      if ((polyline[i] - around).norm() < within) near.push_back(static_cast<int>(i));
  }
  double Distance(const Eigen::Vector3d& q) const {
    if (!polyline.empty()) {
      double best = std::numeric_limits<double>::infinity();
      for (int i : near) {
        const Eigen::Vector3d a = polyline[static_cast<std::size_t>(i)];
        const Eigen::Vector3d ab = polyline[static_cast<std::size_t>(i) + 1] - a;
        const double t = std::clamp((q - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
        best = std::min(best, (q - a - t * ab).norm());
      }
      return best - radius;
    }
    switch (kind) {
      case ContactObject::kSoftBall:
        return (q - centre).norm() - radius;
      case ContactObject::kRigidPen: {
        const double t = std::clamp((q - centre).dot(axis), -half_length, half_length);
        return (q - centre - t * axis).norm() - radius;
      }
      case ContactObject::kFoamBox: {
        const Eigen::Vector3d y = Eigen::Vector3d::UnitZ().cross(axis);
        const Eigen::Vector3d d = q - centre;
        const Eigen::Vector3d local(d.dot(axis), d.dot(y), d.z());
        const Eigen::Vector3d e = local.cwiseAbs() - half;
        return e.cwiseMax(0.0).norm() + std::min(0.0, e.maxCoeff());
      }
    }
    return 0;
  }
};

// The object, fixed in the world, its top at `top` (world), under the array: a standing capsule
// (the pen, rigid, touching with its round end: paper 4 sec. 4.1 tracks contact points), a box
// (stiff foam, as stiff as the sensor's), a sphere (soft: a quarter of the foam's stiffness), in
// series with the sensor's foam (FoamContact).
ObjectShape ShapeOf(ContactObject o, const Eigen::Vector3d& top, double yaw) {
  ObjectShape s;
  s.kind = o;
  s.axis = Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0);
  switch (o) {
    case ContactObject::kRigidPen:  // standing, its round end up: a point contact
      s.radius = 0.004, s.half_length = 0.06;
      s.axis = Eigen::Vector3d::UnitZ();
      s.centre = top - Eigen::Vector3d(0, 0, s.radius + s.half_length);
      break;
    case ContactObject::kFoamBox:
      s.relative_stiffness = 1.0;  // stiff foam, as stiff as the sensor's
      s.half = Eigen::Vector3d(0.009, 0.009, 0.01);
      s.centre = top - Eigen::Vector3d(0, 0, s.half.z());
      break;
    case ContactObject::kSoftBall:
      s.relative_stiffness = 0.25;
      s.radius = 0.03;
      s.centre = top - Eigen::Vector3d(0, 0, s.radius);
      break;
  }
  return s;
}

// The foam contact at one instant: on a 1 mm grid over the pad (where a 4 mm grid finds the
// object near the plane), the indentation d = -(object's signed distance)
// gives the pressure k d + c d_dot (k the foam in series with the object's surface, d_dot the
// pad's speed into the object), >= 0. Returns the points' loads (sensor frame, N) and sets the
// wrench on the pad (world, about `about`).
struct FoamResult {
  std::vector<tactile::PointLoad> loads;
  Eigen::Vector3d force = Eigen::Vector3d::Zero(), torque = Eigen::Vector3d::Zero();
  double normal_n = 0;
};
FoamResult FoamContact(const ObjectShape& shape, const control::Pose& base_from_sensor,
                       const Eigen::Vector3d& velocity, const Eigen::Vector3d& about) {
  FoamResult r;
  const double k = std::isinf(shape.relative_stiffness)
                       ? kFoamStiffness
                       : kFoamStiffness * shape.relative_stiffness / (1 + shape.relative_stiffness);
  const double c = kFoamDamping * k / kFoamStiffness;
  const Eigen::Vector3d z = base_from_sensor.rotation.col(2);  // toward the object
  auto world = [&](double x, double y) { return base_from_sensor * Eigen::Vector3d(x, y, 0); };
  // Coarse 4 mm grid; the 1 mm points within 2 mm of a coarse point that finds the object within
  // 3 mm (a 1 mm point inside it is at most 2.8 mm from a coarse point, whose distance is then
  // below the indentation plus 2.8 mm).
  std::vector<char> fine(84 * 84, 0);
  bool any = false;
  for (int iy = 0; iy <= 20; ++iy)
    for (int ix = 0; ix <= 20; ++ix) {
      if (shape.Distance(world(-0.04 + 0.004 * ix, -0.04 + 0.004 * iy)) >= 0.003) continue;
      any = true;
      for (int fy = std::max(0, 4 * iy - 2 + 2); fy <= std::min(83, 4 * iy + 2 + 2); ++fy)
        for (int fx = std::max(0, 4 * ix - 2 + 2); fx <= std::min(83, 4 * ix + 2 + 2); ++fx)
          fine[static_cast<std::size_t>(fy * 84 + fx)] = 1;
    }
  if (!any) return r;
  const double speed_in = velocity.dot(z);
  Eigen::Vector3d tangential = velocity - speed_in * z;
  for (int fy = 0; fy < 84; ++fy)
    for (int fx = 0; fx < 84; ++fx) {
      if (!fine[static_cast<std::size_t>(fy * 84 + fx)]) continue;
      const double x = -0.042 + 0.001 * fx, y = -0.042 + 0.001 * fy;  // 1 mm grid, pad's extent
      const Eigen::Vector3d p = world(x, y);
      const double depth = -shape.Distance(p);
      if (depth <= 0) continue;
      const double pressure = std::max(0.0, k * depth + c * speed_in);
      const double f = pressure * 1e-6;  // 1 mm^2
      r.loads.push_back({Eigen::Vector2d(x, y), f});
      r.normal_n += f;
      const Eigen::Vector3d push = -f * z;  // the object pushes the pad back
      r.force += push;
      r.torque += (p - about).cross(push);
    }
  // Friction against the sliding, at the loads' centre.
  if (r.normal_n > 0) {
    const double v = tangential.norm();
    const Eigen::Vector3d drag = -kFriction * r.normal_n * tangential / std::max(v, 1e-3);
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    for (const tactile::PointLoad& l : r.loads) centre += l.force_n * l.position_m;
    centre /= r.normal_n;
    r.force += drag;
    r.torque += (world(centre.x(), centre.y()) - about).cross(drag);
  }
  return r;
}

std::string ObjectXml(ContactObject o, const Eigen::Vector3d& top, double yaw) {
  const std::string common = " contype=\"0\" conaffinity=\"0\"";  // drawn; FoamContact touches
  switch (o) {
    case ContactObject::kRigidPen: {
      const double r = 0.004;
      const Eigen::Vector3d c = top - Eigen::Vector3d(0, 0, r + 0.06);
      const Eigen::Vector3d d = Eigen::Vector3d::UnitZ();
      return "<geom name=\"object\" type=\"capsule\" size=\"" + Num(r) + "\" fromto=\"" +
             Vec(c - 0.06 * d) + " " + Vec(c + 0.06 * d) + "\"" + common +
             " rgba=\"0.1 0.2 0.8 1\"/>";
    }
    case ContactObject::kFoamBox: {
      const double h = 0.01;
      return "<geom name=\"object\" type=\"box\" size=\"0.009 0.009 " + Num(h) + "\" pos=\"" +
             Vec(top - Eigen::Vector3d(0, 0, h)) + "\" euler=\"0 0 " + Num(yaw) + "\"" + common +
             " rgba=\"0.9 0.8 0.2 1\"/>";
    }
    case ContactObject::kSoftBall: {
      const double r = 0.03;
      return "<geom name=\"object\" type=\"sphere\" size=\"" + Num(r) + "\" pos=\"" +
             Vec(top - Eigen::Vector3d(0, 0, r)) + "\"" + common + " rgba=\"0.8 0.2 0.2 1\"/>";
    }
  }
  return "";
}

// The per-step and per-cycle halves of the tactile loop, shared by the scenarios: the foam's
// wrench on the pad (and its loads, summed per 1 mm point over the cycle), and the cycle's image
// (the loads averaged over its steps: the sensor integrates over its sampling period; spread by
// the foam, 1.5 mm, into the tactels; read and calibrated) and features.
using CycleLoads = std::map<std::pair<int, int>, double>;

void ApplyFoam(const control::SerialArm& arm, const Eigen::VectorXd& q, const Eigen::VectorXd& qv,
               const control::Pose& hand_from_sensor, const ObjectShape& shape, int pad_body,
               mjData* d, CycleLoads* cycle_loads) {
  const control::Pose base_from_sensor = arm.BaseFromPalm(q) * hand_from_sensor;
  const control::Jacobian j = control::SensorJacobian(arm, q, hand_from_sensor);
  const Eigen::Vector3d velocity = (j * qv).head<3>();
  const Eigen::Vector3d com(d->xipos[3 * pad_body], d->xipos[3 * pad_body + 1],
                            d->xipos[3 * pad_body + 2]);
  const FoamResult foam = FoamContact(shape, base_from_sensor, velocity, com);
  for (int i = 0; i < 3; ++i) {
    d->xfrc_applied[6 * pad_body + i] = foam.force[i];
    d->xfrc_applied[6 * pad_body + 3 + i] = foam.torque[i];
  }
  for (const tactile::PointLoad& l : foam.loads)
    (*cycle_loads)[{static_cast<int>(std::lround(l.position_m.x() * 1000)),
                    static_cast<int>(std::lround(l.position_m.y() * 1000))}] += l.force_n;
}

tactile::ArrayFeatures SenseCycle(CycleLoads* cycle_loads, int steps,
                                  const tactile::ArrayGeometry& g,
                                  const tactile::ArrayModel& sensor,
                                  const tactile::ArrayCalibration& cal, std::mt19937* noise) {
  std::vector<tactile::PointLoad> loads;
  for (const auto& [key, f] : *cycle_loads)
    loads.push_back({Eigen::Vector2d(key.first * 0.001, key.second * 0.001), f / steps});
  cycle_loads->clear();
  const tactile::Image image =
      cal.Apply(sensor.Read(tactile::PressureFromLoads(g, loads, 0.0015), noise));
  return tactile::ExtractFeatures(image, g);
}

}  // namespace

const char* ContactObjectName(ContactObject object) {
  switch (object) {
    case ContactObject::kRigidPen:
      return "rigid-pen";
    case ContactObject::kFoamBox:
      return "foam-box";
    case ContactObject::kSoftBall:
      return "soft-ball";
  }
  return "";
}

ContactResult RunContact(const ContactOptions& o) {
  if (!(o.target_kpa > 0) || !(o.servo_s > 0) || !(o.steady_s > 0) || !(o.approach_speed > 0) ||
      !(o.max_offset_m >= 0))
    throw std::invalid_argument(
        "sim contact: target, durations and approach speed must be > 0, the offset >= 0");
  const tactile::ArrayGeometry g;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  // The start: the palm pointing down (sim reach's start), the object under the array's centre
  // moved by up to max_offset_m in a random direction and turned by a random yaw, its top 1.5 cm
  // below the sensing plane.
  const control::SerialArm arm = control::KukaLwr4();
  Eigen::VectorXd q0 = TactileStartQ();
  const control::Pose hand_from_sensor = HandFromArray();
  const control::Pose sensor0 = arm.BaseFromPalm(q0) * hand_from_sensor;
  const double direction = 2 * M_PI * u(rng), yaw = M_PI * u(rng);
  const double offset = o.max_offset_m * std::sqrt(u(rng));
  const Eigen::Vector3d off_s(offset * std::cos(direction), offset * std::sin(direction), 0.015);
  const Eigen::Vector3d top = sensor0 * off_s;

  SceneSpec spec;
  spec.robots_dir = o.robots_dir;
  spec.flange_xml = ArrayXml();
  spec.world_xml = ObjectXml(o.object, top, yaw);
  Scene scene(spec);
  mjModel* m = scene.model();
  mjData* d = scene.data();
  const int pad_body = mj_name2id(m, mjOBJ_BODY, "pad");
  if (pad_body < 0) throw std::logic_error("sim contact: the scene lacks the pad");
  const ObjectShape shape = ShapeOf(o.object, top, yaw);
  for (int i = 0; i < 7; ++i) d->qpos[i] = q0[i];
  mj_forward(m, d);

  // The physical sensor and its bench calibration (one sensor per seed).
  const tactile::ArrayModel sensor(g, static_cast<std::uint32_t>(o.seed * 7919u + 17u));
  std::mt19937 noise(static_cast<std::uint32_t>(o.seed));
  const tactile::ArrayCalibration cal = tactile::CalibrateOnBench(sensor, 1.0, 11, 20, &noise);
  control::TactileServoOptions so;
  so.kp = Eigen::Vector4d(o.kp_position, o.kp_position, o.kp_pressure, 0);
  so.ki = Eigen::Vector4d(0, 0, o.ki_pressure, 0);
  so.kd = Eigen::Vector4d(o.kd_position, o.kd_position, o.kd_pressure, 0);
  so.projector << 1, 1, 1, 0, 0, 0;  // paper 4 sec. 4.1
  control::TactileServo servo(so);
  tactile::MovingAverage smooth(10);  // sec. 4: the pressure over the last 10 samples (40 ms)

  const double dt = m->opt.timestep;
  const int cycle = std::max(1, static_cast<int>(std::lround(0.004 / dt)));  // 250 Hz
  Eigen::VectorXd q_des = q0, q_dot = Eigen::VectorXd::Zero(7);
  ContactResult r;
  r.object = ContactObjectName(o.object);
  bool servoing = false;
  double contact_at = 0;
  const double approach_limit_s = 10.0;
  CycleLoads cycle_loads;
  for (long step = 0;; ++step) {
    const double t = step * dt;
    if (servoing && t - contact_at > o.servo_s) break;
    if (!servoing && t > approach_limit_s) break;
    Eigen::VectorXd q, qv;
    ReadJoints(d, &q, &qv);
    if (step % cycle == 0) {
      const tactile::ArrayFeatures f = SenseCycle(&cycle_loads, cycle, g, sensor, cal, &noise);
      const double smoothed = f.contact ? smooth.Add(f.pressure_kpa) : 0.0;
      control::Twist v = control::Twist::Zero();
      if (!servoing && f.contact && smoothed >= 0.2 * o.target_kpa) {
        servoing = true;  // paper 4 sec. 4: "as soon as a pressure threshold is exceeded"
        contact_at = t;
        r.contact_time_s = t;
      }
      if (servoing) {
        Eigen::Vector4d error = Eigen::Vector4d::Zero();
        if (f.contact) {
          error << f.cop_m.x(), f.cop_m.y(), o.target_kpa - smoothed, 0;
        } else {
          ++r.contact_lost_cycles;
          error << 0, 0, o.target_kpa, 0;  // no contact: press on toward the object
        }
        v = servo.Step(error, control::Twist::Zero(), cycle * dt);
        const double ts = t - contact_at;
        r.trace.push_back({ts, f.pressure_kpa, smoothed, f.cop_tactel.x() - 0.5 * (g.cols - 1),
                           f.cop_tactel.y() - 0.5 * (g.rows - 1), f.force_n, f.area});
        r.max_pressure_kpa = std::max(r.max_pressure_kpa, f.pressure_kpa);
      } else {
        v[2] = o.approach_speed;  // toward the object along the array's normal
      }
      q_dot = CommandTwist(arm, q, hand_from_sensor, v);
    }
    ServoJoints(q, qv, q_dot, dt, &q_des, d);
    ApplyFoam(arm, q, qv, hand_from_sensor, shape, pad_body, d, &cycle_loads);
    mj_step(m, d);
  }
  if (!servoing) return r;  // never touched: contact_time_s stays -1
  // Response times: the last time the signal was outside its band, then the steady window.
  double last_p_out = 0, last_c_out = 0;
  for (const ContactSample& s : r.trace) {
    if (std::abs(s.smoothed_kpa - o.target_kpa) > 0.05 * o.target_kpa) last_p_out = s.time_s;
    if (std::hypot(s.cop_x_tactel, s.cop_y_tactel) > 0.2 || s.area_tactels == 0)
      last_c_out = s.time_s;
  }
  const double end = r.trace.back().time_s;
  r.pressure_response_s = last_p_out < end ? last_p_out : -1;
  r.position_response_s = last_c_out < end ? last_c_out : -1;
  const double from = std::max(last_p_out, last_c_out);
  std::vector<double> p, x, y;
  for (const ContactSample& s : r.trace) {
    if (s.time_s <= from || s.time_s > from + o.steady_s) continue;
    p.push_back(s.smoothed_kpa - o.target_kpa);
    x.push_back(s.cop_x_tactel);
    y.push_back(s.cop_y_tactel);
  }
  r.window_s = p.empty() ? 0 : std::min(o.steady_s, end - from);
  r.steady_error_kpa = Mean(p);
  r.steady_std_kpa = Std(p);
  r.steady_cop_error_tactel[0] = Mean(x);
  r.steady_cop_error_tactel[1] = Mean(y);
  r.steady_cop_std_tactel[0] = Std(x);
  r.steady_cop_std_tactel[1] = Std(y);
  return r;
}

EdgeResult RunEdge(const EdgeOptions& o) {
  if (!(o.target_kpa > 0) || !(o.duration_s > o.settle_s) || !(o.settle_s >= 0) ||
      !(o.guidance_speed > 0))
    throw std::invalid_argument(
        "sim edge: target and guidance speed must be > 0, the duration longer than the settling");
  const tactile::ArrayGeometry g;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const control::SerialArm arm = control::KukaLwr4();
  Eigen::VectorXd q0 = TactileStartQ();
  const control::Pose hand_from_sensor = HandFromArray();
  // The array levelled to the table first (the experimenter's set-up: sim reach's start tilts it
  // by 1.6 mrad, which over a line imprint 8 cm long is more than the foam's indentation, so the
  // imprint's pressure, and its centre along the line, would follow the tilt).
  for (int it = 0; it < 50; ++it) {
    const control::Pose s0 = arm.BaseFromPalm(q0) * hand_from_sensor;
    const Eigen::Vector3d e = s0.rotation.col(2).cross(-Eigen::Vector3d::UnitZ());
    control::Twist level = control::Twist::Zero();
    level.tail<3>() = s0.rotation.transpose() * e;
    const control::Task task = control::SensorTwistTask(arm, q0, hand_from_sensor, level);
    q0 += control::DampedPseudoInverse(task.jacobian) * task.velocity;
  }
  const control::Pose sensor0 = arm.BaseFromPalm(q0) * hand_from_sensor;
  // The cable: from under the array's centre (5 mm aside at most), its start tangent within 20
  // degrees of the sensor's y axis, on toward the arm's reachable side (sim reach's direction);
  // lateral sinusoid of amplitude 1-3 cm and wavelength 20-35 cm, zero slope at the start.
  Eigen::Vector3d ys = sensor0.rotation.col(1);
  ys.z() = 0;
  ys.normalize();
  const double sign = ys.dot(Eigen::Vector3d(0.25, 0.35, 0)) >= 0 ? 1.0 : -1.0;
  const double turn = (u(rng) - 0.5) * 40.0 * M_PI / 180.0;
  const Eigen::Vector3d along = Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitZ()) * (sign * ys);
  const Eigen::Vector3d side = Eigen::Vector3d::UnitZ().cross(along);
  EdgeResult r;
  r.amplitude_m = 0.01 + 0.02 * u(rng);
  r.wavelength_m = 0.20 + 0.15 * u(rng);
  const double start_offset = (u(rng) - 0.5) * 0.01;
  const double radius = 0.004;
  const Eigen::Vector3d origin =
      sensor0 * Eigen::Vector3d(0, 0, 0.015 + radius) + start_offset * side - 0.04 * along;
  ObjectShape cable;
  cable.kind = ContactObject::kRigidPen;
  cable.radius = radius;
  std::vector<double> arc;
  for (double s = 0; s <= 0.5 + 1e-9; s += 0.005) {
    // Zero slope at s = 0.04 (under the centre): the sine's phase puts a crest there.
    const double lateral = r.amplitude_m * (std::cos(2 * M_PI * (s - 0.04) / r.wavelength_m) - 1.0);
    cable.polyline.push_back(origin + s * along + lateral * side);
    r.cable.push_back(cable.polyline.back().head<2>());
    arc.push_back(
        arc.empty()
            ? 0.0
            : arc.back() +
                  (cable.polyline.back() - cable.polyline[cable.polyline.size() - 2]).norm());
  }
  // The cable drawn as capsules (not colliding: FoamContact touches).
  std::string xml;
  for (std::size_t i = 0; i + 1 < cable.polyline.size(); ++i)
    xml += "<geom type=\"capsule\" size=\"" + Num(radius) + "\" fromto=\"" +
           Vec(cable.polyline[i]) + " " + Vec(cable.polyline[i + 1]) +
           "\" contype=\"0\" conaffinity=\"0\" rgba=\"0.1 0.1 0.1 1\"/>";
  SceneSpec spec;
  spec.robots_dir = o.robots_dir;
  spec.flange_xml = ArrayXml();
  spec.world_xml = xml;
  Scene scene(spec);
  mjModel* m = scene.model();
  mjData* d = scene.data();
  const int pad_body = mj_name2id(m, mjOBJ_BODY, "pad");
  if (pad_body < 0) throw std::logic_error("sim edge: the scene lacks the pad");
  for (int i = 0; i < 7; ++i) d->qpos[i] = q0[i];
  mj_forward(m, d);

  const tactile::ArrayModel sensor(g, static_cast<std::uint32_t>(o.seed * 7919u + 23u));
  std::mt19937 noise(static_cast<std::uint32_t>(o.seed + 1000));
  const tactile::ArrayCalibration cal = tactile::CalibrateOnBench(sensor, 1.0, 11, 20, &noise);
  control::TactileServoOptions so;
  so.kp = Eigen::Vector4d(o.kp_position, o.kp_position, o.kp_pressure, o.kp_angle);
  so.projector << 1, 1, 1, 0, 0, 1;  // paper 4 sec. 4.4
  control::TactileServo servo(so);
  tactile::MovingAverage smooth(10), smooth_angle(10, true);
  control::Twist guidance = control::Twist::Zero();
  guidance[1] = sign * o.guidance_speed;  // along the sensor's y, toward the cable's run

  const double dt = m->opt.timestep;
  const int cycle = std::max(1, static_cast<int>(std::lround(0.004 / dt)));
  Eigen::VectorXd q_des = q0, q_dot = Eigen::VectorXd::Zero(7);
  bool servoing = false;
  double contact_at = 0;
  CycleLoads cycle_loads;
  std::vector<double> lateral, angle, pressure;
  double along_start = -1, along_end = 0, last_angle = M_PI / 2;
  for (long step = 0;; ++step) {
    const double t = step * dt;
    if (servoing && t - contact_at > o.duration_s) break;
    if (!servoing && t > 10.0) break;
    Eigen::VectorXd q, qv;
    ReadJoints(d, &q, &qv);
    const control::Pose base_from_sensor = arm.BaseFromPalm(q) * hand_from_sensor;
    if (step % cycle == 0) {
      cable.Near(base_from_sensor.translation, 0.08);
      const tactile::ArrayFeatures f = SenseCycle(&cycle_loads, cycle, g, sensor, cal, &noise);
      const double p = f.contact ? smooth.Add(f.pressure_kpa) : 0.0;
      control::Twist v = control::Twist::Zero();
      if (!servoing && f.contact && p >= 0.2 * o.target_kpa) {
        servoing = true;
        contact_at = t;
        r.contact_time_s = t;
      }
      if (servoing) {
        Eigen::Vector4d error(0, 0, o.target_kpa, 0);
        if (f.contact) {
          // The cable should run along y: alpha* = pi/2, the error modulo pi.
          // Without an orientation this cycle (a region too short or round) the last one holds.
          if (f.orientation_rad) last_angle = smooth_angle.Add(*f.orientation_rad);
          const double a = last_angle;
          error << f.cop_m.x(), f.cop_m.y(), o.target_kpa - p, control::WrapHalfPi(a - M_PI / 2);
        } else if (t - contact_at >= o.settle_s) {
          ++r.contact_lost_cycles;
        }
        v = servo.Step(error, f.contact ? guidance : control::Twist::Zero(), cycle * dt);
        // The truth: the sensor's centre against the cable's centre line, in the table plane.
        const Eigen::Vector2d c = base_from_sensor.translation.head<2>();
        double best = std::numeric_limits<double>::infinity(), at = 0;
        Eigen::Vector2d tangent = Eigen::Vector2d::UnitX();
        for (std::size_t i = 0; i + 1 < r.cable.size(); ++i) {
          const Eigen::Vector2d ab = r.cable[i + 1] - r.cable[i];
          const double s = std::clamp((c - r.cable[i]).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
          const double dist = (c - r.cable[i] - s * ab).norm();
          if (dist < best)
            best = dist, at = arc[i] + s * (arc[i + 1] - arc[i]), tangent = ab.normalized();
        }
        Eigen::Vector2d y = base_from_sensor.rotation.col(1).head<2>().normalized();
        const double ang = std::acos(std::min(1.0, std::abs(y.dot(tangent)))) * 180 / M_PI;
        const double ts = t - contact_at;
        r.trace.push_back({ts, c, best, ang, p, at});
        if (ts >= o.settle_s) {
          lateral.push_back(best);
          angle.push_back(ang);
          pressure.push_back(p - o.target_kpa);
          if (along_start < 0) along_start = at;
          along_end = at;
        }
      } else {
        v[2] = 0.005;  // approach along the array's normal
      }
      q_dot = CommandTwist(arm, q, hand_from_sensor, v);
    }
    ServoJoints(q, qv, q_dot, dt, &q_des, d);
    ApplyFoam(arm, q, qv, hand_from_sensor, cable, pad_body, d, &cycle_loads);
    mj_step(m, d);
  }
  if (lateral.empty()) return r;
  std::vector<double> sorted = lateral;
  std::sort(sorted.begin(), sorted.end());
  r.lateral_mean_m = Mean(lateral);
  r.lateral_p95_m =
      sorted[std::min(sorted.size() - 1, static_cast<std::size_t>(0.95 * sorted.size()))];
  r.lateral_max_m = sorted.back();
  r.angle_mean_deg = Mean(angle);
  r.angle_max_deg = *std::max_element(angle.begin(), angle.end());
  r.pressure_error_rel = std::abs(Mean(pressure)) / o.target_kpa;
  r.pressure_std_rel = Std(pressure) / o.target_kpa;
  r.travelled_m = along_end - along_start;
  return r;
}

}  // namespace toolframe::sim
