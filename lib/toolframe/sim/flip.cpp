#include "toolframe/sim/flip.h"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <stdexcept>

#include "toolframe/articulation/stages.h"
#include "toolframe/control/arm.h"
#include "toolframe/control/tactile_servo.h"
#include "toolframe/sim/arm_loop.h"
#include "toolframe/sim/scene.h"
#include "toolframe/tactile/fingertip.h"

namespace toolframe::sim {
namespace {

const auto& Num = XmlNumber;
const auto& Vec = XmlVector;
constexpr double kDeg = M_PI / 180.0;

// The fingertip at the flange: its axis (the sensor's z) along the palm's x, 5 cm below the
// flange; the pad's centre normal (the sensor's y) along the palm's z, away from the flange.
control::Pose HandFromFingertip() {
  control::Pose p;
  p.rotation.col(0) = Eigen::Vector3d::UnitY();
  p.rotation.col(1) = Eigen::Vector3d::UnitZ();
  p.rotation.col(2) = Eigen::Vector3d::UnitX();
  p.translation = Eigen::Vector3d(0, 0, 0.05);
  return p;
}

// The skin: a Winkler layer over the finger's 24 mm, 1000 N/m for a full line contact (0.5 mm at
// 0.5 N), damping 3 N s/m; frictionless (the flap's face is smooth and the flip slides the
// contact along it). Computed in 25 slices of 1 mm across the finger's axis.
constexpr double kHalfLength = 0.012, kSlice = 0.001;
constexpr double kStiffness = 1000.0 / 0.024, kDamping = 3.0 / 0.024;  // per metre of finger
constexpr double kSpread = 0.0025;  // the skin spreads a load over the taxels, m

struct Flap {
  Eigen::Vector3d hinge = Eigen::Vector3d::Zero();         // the hinge's point (the body's origin)
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // body axes: x along, y hinge, z face
  double length = 0, width = 0, centre_y = 0;
};

struct SkinContact {
  std::array<double, 12> readings{};  // the taxels' loads, before the bench gain and the noise
  Eigen::Vector3d force = Eigen::Vector3d::Zero();   // on the finger (world)
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();  // on the flap, about `about` (world)
  double normal_n = 0;
  Eigen::Vector3d centroid_s = Eigen::Vector3d::Zero();  // force-weighted (sensor frame), sum
};

// One instant's contact of the finger (pose `s`, its axis point velocity `v` and angular
// velocity `w`) with the flap's face (the plane z = 0 of `flap`, moving at `flap_w` about the
// hinge), within the face's rectangle.
SkinContact Touch(const tactile::FingertipGeometry& g, const control::Pose& s,
                  const Eigen::Vector3d& v, const Eigen::Vector3d& w, const Flap& flap,
                  const Eigen::Vector3d& flap_w, const Eigen::Vector3d& about) {
  SkinContact c;
  const Eigen::Vector3d n_face = flap.rotation.col(2);  // toward the finger
  const Eigen::Vector3d axis = s.rotation.col(2);
  Eigen::Vector3d u = -n_face - (-n_face).dot(axis) * axis;  // the slices' lowest direction
  if (u.norm() < 1e-6) return c;
  u.normalize();
  for (int i = 0; i <= 24; ++i) {
    const double z = -kHalfLength + kSlice * i;
    const Eigen::Vector3d p = s.translation + z * axis + g.radius_m * u;
    const double depth = -(p - flap.hinge).dot(n_face);
    if (depth <= 0) continue;
    const Eigen::Vector3d local = flap.rotation.transpose() * (p - flap.hinge);
    if (local.x() < 0 || local.x() > flap.length ||
        std::abs(local.y() - flap.centre_y) > 0.5 * flap.width)
      continue;
    const Eigen::Vector3d finger_v = v + w.cross(p - s.translation);
    const Eigen::Vector3d face_v = flap_w.cross(p - flap.hinge);
    const double closing = (finger_v - face_v).dot(-n_face);
    const double f = std::max(0.0, (kStiffness * depth + kDamping * closing) * kSlice);
    if (f <= 0) continue;
    c.normal_n += f;
    c.force += f * n_face;
    c.torque += (p - about).cross(-f * n_face);
    const Eigen::Vector3d p_s = s.rotation.transpose() * (p - s.translation);
    c.centroid_s += f * p_s;
    const std::vector<double> r =
        tactile::FingertipReadings(g, p_s, s.rotation.transpose() * (f * n_face), kSpread);
    for (std::size_t k = 0; k < c.readings.size(); ++k) c.readings[k] += r[k];
  }
  return c;
}

// The distance on the skin from the pad's centre of a point near the surface (sensor frame).
double SkinDistance(const Eigen::Vector3d& p, double radius) {
  return std::hypot(radius * std::atan2(p.x(), p.y()), p.z());
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) / kDeg;
}

// A unit vector perpendicular to `v`, in a random direction.
Eigen::Vector3d RandomPerpendicular(const Eigen::Vector3d& v, std::mt19937_64* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d r(n(*rng), n(*rng), n(*rng));
  r -= r.dot(v) * v;
  return r.norm() > 1e-9 ? r.normalized() : v.unitOrthogonal();
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

}  // namespace

const char* FlipRollName(FlipRoll roll) {
  switch (roll) {
    case FlipRoll::kVision:
      return "vision";
    case FlipRoll::kTactile:
      return "tactile";
    case FlipRoll::kNone:
      return "none";
  }
  return "";
}

FlipResult RunFlip(const FlipOptions& o) {
  if (!(o.target_force_n > 0) || !(o.push_speed > 0) || !(o.goal_deg > 0 && o.goal_deg <= 100) ||
      !(o.hold_s > 1) || !(o.time_limit_s > 0) || !(o.camera_hz > 0) ||
      !(o.normal_noise_deg >= 0) || !(o.edge_on_deg >= 0))
    throw std::invalid_argument(
        "sim flip: force, push speed, limits and camera rate must be > 0, the goal in (0, 100] "
        "deg, the hold > 1 s");
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto uniform = [&](double a, double b) { return a + (b - a) * u(rng); };
  const tactile::FingertipGeometry g = tactile::DefaultFingertip();
  const control::SerialArm arm = control::KukaLwr4();
  const Eigen::VectorXd q0 = TactileStartQ();
  const control::Pose hand_from_sensor = HandFromFingertip();
  const control::Pose s0 = arm.BaseFromPalm(q0) * hand_from_sensor;
  const Eigen::Vector3d x0 = s0.rotation.col(0), y0 = s0.rotation.col(1), z0 = s0.rotation.col(2);

  // The flap: its face turned from the pad by 10-25 deg about the finger's axis and tilted by up
  // to 2 deg about the sensor's x, 4 mm beyond the pad; the hinge 4-8 cm from the contact, turned
  // by up to 5 deg within the face; the flap 2-5 cm longer than that, 4-8 cm wide, 20-60 g.
  FlipResult r;
  const double misalign = (u(rng) < 0.5 ? -1 : 1) * uniform(10, 25) * kDeg;
  const double tilt = uniform(-2, 2) * kDeg;
  const Eigen::Vector3d push = Eigen::AngleAxisd(misalign, z0) * Eigen::AngleAxisd(tilt, x0) * y0;
  const Eigen::Vector3d n_face0 = -push;
  r.start_misalignment_deg = std::abs(misalign) / kDeg;
  Eigen::Vector3d k = (z0 - z0.dot(n_face0) * n_face0).normalized();
  k = Eigen::AngleAxisd(uniform(-5, 5) * kDeg, n_face0) * k;
  const Eigen::Vector3d e = k.cross(n_face0);  // from the hinge toward the contact
  r.radius_m = uniform(0.04, 0.08);
  r.length_m = r.radius_m + uniform(0.02, 0.05);
  r.width_m = uniform(0.04, 0.08);
  r.mass_kg = uniform(0.02, 0.06);
  const Eigen::Vector3d contact0 = s0.translation + (g.radius_m + 0.004) * push;
  Flap flap;
  flap.hinge = contact0 - r.radius_m * e;
  flap.rotation.col(0) = e;
  flap.rotation.col(2) = n_face0;
  flap.rotation.col(1) = n_face0.cross(e);  // the hinge axis: +angle pushes the face along `push`
  flap.length = r.length_m;
  flap.width = r.width_m;
  flap.centre_y = uniform(-1, 1) * (0.5 * r.width_m - 0.016);
  const Eigen::Vector3d hinge_axis = flap.rotation.col(1);
  // The hinge holds the flap (a stiff hinge): its dry friction exceeds the weight's largest
  // torque over the flip plus 0.6-0.9 N at the contact, so the flap moves only when pushed and
  // phase 2's 0.5 N does not move it.
  const double thickness = 0.003;
  double gravity_max = 0;
  for (double a = 0; a <= o.goal_deg + 20; a += 1) {
    const Eigen::Vector3d com =
        Eigen::AngleAxisd(a * kDeg, hinge_axis) *
        (0.5 * r.length_m * e + flap.centre_y * hinge_axis - 0.5 * thickness * n_face0);
    gravity_max = std::max(
        gravity_max, std::abs(com.cross(r.mass_kg * Eigen::Vector3d(0, 0, -9.81)).dot(hinge_axis)));
  }
  r.friction_nm = gravity_max + uniform(0.6, 0.9) * r.radius_m;
  r.damping = uniform(0.005, 0.02);
  // The camera looks across the flip: the flap is edge-on at 45-70 deg.
  r.edge_on_at_deg = uniform(45, 70);
  const Eigen::Vector3d view =
      (Eigen::AngleAxisd(r.edge_on_at_deg * kDeg, hinge_axis) * e + 0.3 * hinge_axis).normalized();

  const std::string finger_xml =
      "<body name=\"fingertip\"><inertial pos=\"0 0 0.03\" mass=\"0.1\" diaginertia=\"0.00005 "
      "0.00005 0.00005\"/><geom type=\"capsule\" fromto=\"0 0 0 0 0 0.044\" size=\"0.006\" "
      "contype=\"0\" conaffinity=\"0\" rgba=\"0.3 0.3 0.35 1\"/><geom type=\"cylinder\" "
      "fromto=\"-0.012 0 0.05 0.012 0 0.05\" size=\"0.008\" contype=\"0\" conaffinity=\"0\" "
      "rgba=\"0.9 0.6 0.2 1\"/></body>";
  const std::string flap_xml =
      "<body name=\"flap\" pos=\"" + Vec(flap.hinge) + "\" xyaxes=\"" + Vec(e) + " " +
      Vec(flap.rotation.col(1)) +
      "\"><joint name=\"hinge\" type=\"hinge\" axis=\"0 1 0\" "
      "pos=\"0 0 0\" limited=\"true\" range=\"-0.2 2.2\" damping=\"" +
      Num(r.damping) + "\" frictionloss=\"" + Num(r.friction_nm) +
      "\" armature=\"0.0002\" solreffriction=\"0.002 1\" solimpfriction=\"0.999 0.9999 "
      "0.001\"/><geom type=\"box\" "
      "pos=\"" +
      Vec(Eigen::Vector3d(0.5 * r.length_m, flap.centre_y, -0.5 * thickness)) + "\" size=\"" +
      Vec(Eigen::Vector3d(0.5 * r.length_m, 0.5 * r.width_m, 0.5 * thickness)) + "\" mass=\"" +
      Num(r.mass_kg) +
      "\" contype=\"0\" conaffinity=\"0\" rgba=\"0.2 0.5 0.8 "
      "1\"/></body><geom name=\"handle\" type=\"box\" pos=\"" +
      Vec(flap.hinge - 0.06 * e + flap.centre_y * hinge_axis - 0.006 * n_face0) + "\" xyaxes=\"" +
      Vec(e) + " " + Vec(hinge_axis) + "\" size=\"" +
      Vec(Eigen::Vector3d(0.06, 0.5 * r.width_m, 0.006)) +
      "\" contype=\"0\" conaffinity=\"0\" rgba=\"0.4 0.3 0.2 1\"/>";
  SceneSpec spec;
  spec.robots_dir = o.robots_dir;
  spec.flange_xml = finger_xml;
  spec.world_xml = flap_xml;
  Scene scene(spec);
  mjModel* m = scene.model();
  mjData* d = scene.data();
  const int flap_body = mj_name2id(m, mjOBJ_BODY, "flap");
  const int hinge = mj_name2id(m, mjOBJ_JOINT, "hinge");
  if (flap_body < 0 || hinge < 0) throw std::logic_error("sim flip: the scene lacks the flap");
  const int hinge_q = m->jnt_qposadr[hinge], hinge_v = m->jnt_dofadr[hinge];
  for (int i = 0; i < 7; ++i) d->qpos[i] = q0[i];
  mj_forward(m, d);

  // The fingertip's bench calibration: a flat plate pressed squarely on the pad's centre with a
  // known force; the gain makes |sum f_i n_i| read that force.
  double gain = 1;
  {
    control::Pose bench;
    Flap plate;
    plate.hinge = Eigen::Vector3d(-0.05, g.radius_m - 0.0005, 0);
    plate.rotation.col(0) = Eigen::Vector3d::UnitX();
    plate.rotation.col(2) = -Eigen::Vector3d::UnitY();
    plate.rotation.col(1) = plate.rotation.col(2).cross(plate.rotation.col(0));
    plate.length = 0.1, plate.width = 0.1, plate.centre_y = 0;
    const SkinContact c = Touch(g, bench, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), plate,
                                Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    std::vector<double> readings(c.readings.begin(), c.readings.end());
    const tactile::FingertipFeatures f = tactile::ExtractFingertipFeatures(g, readings, 0.0);
    if (!(f.force.norm() > 0)) throw std::logic_error("sim flip: the bench press reads nothing");
    gain = c.normal_n / f.force.norm();
  }
  const double taxel_noise = 0.003, threshold = 0.015;  // N; the threshold 5 sigma
  std::normal_distribution<double> noise(0.0, 1.0);

  // The tracker model: the axis within 0.5 deg and 2 mm (toolframe flap's causal axis, once the
  // flap has turned: docs/results.md), a fixed 0.5 deg bias, noise per frame.
  const Eigen::Vector3d k_est =
      Eigen::AngleAxisd(0.5 * kDeg, RandomPerpendicular(hinge_axis, &rng)) * hinge_axis;
  const Eigen::Vector3d h_est = flap.hinge + 0.002 * RandomPerpendicular(hinge_axis, &rng);
  const Eigen::Matrix3d bias =
      Eigen::AngleAxisd(0.5 * kDeg, RandomPerpendicular(n_face0, &rng)).toRotationMatrix();
  articulation::FlapAngleFilter filter(articulation::AngleFilterOptions{});
  Eigen::Vector3d nf0 = Eigen::Vector3d::Zero(), nf = -n_face0, last_true = -n_face0;
  int nf0_frames = 0;
  double last_rate = 0;  // eq. 6's theta_dot at the last camera frame, rad/s
  bool visible = true;
  std::vector<Eigen::Vector3d> contact_history;  // world, per camera frame
  Eigen::Vector3d last_contact = contact0;       // the last measured contact point (world)

  // Eq. 1's servos: feature error [dx, dz, dfx, dfy, dfz, dalpha] (the contact's position from the
  // pad's centre, the force error f* - f, no edge); P per phase (docs/tactile.md): the force along
  // the normal (v_y), the tilt (w_x), and in phase 2 (and with tactile rolling) the roll (w_z).
  // The sliding entries are off: in SI units eq. 1's ones slide a metre per radian rolled.
  auto servo_with = [&](bool roll) {
    control::TactileServoOptions so;
    so.inverse_jacobian = control::FingertipInverseJacobian();
    so.projector << 0, 1, 0, 1, 0, roll ? 1 : 0;
    so.kp = Eigen::VectorXd::Zero(6);
    so.kp << o.kp_roll, o.kp_tilt, 0, o.kp_force, 0, 0;
    so.ki = Eigen::VectorXd::Zero(6);
    so.kd = Eigen::VectorXd::Zero(6);
    return control::TactileServo(so);
  };
  control::TactileServo hold_servo = servo_with(o.centre_before);
  control::TactileServo flip_servo = servo_with(o.roll == FlipRoll::kTactile);

  const double dt = m->opt.timestep;
  const int cycle = std::max(1, static_cast<int>(std::lround(0.004 / dt)));  // 250 Hz
  const int camera_every = std::max(1, static_cast<int>(std::lround(1.0 / (o.camera_hz * dt))));
  Eigen::VectorXd q_des = q0, q_dot = Eigen::VectorXd::Zero(7);
  int phase = 1;
  double phase_at = 0, lost_since = -1;
  std::array<double, 12> cycle_readings{};
  double cycle_force = 0;
  Eigen::Vector3d cycle_centroid = Eigen::Vector3d::Zero();
  std::vector<double> hold_force, hold_contact, contact_mm, force, alignment, align_t, blind_align;
  long cycles = 0;
  for (long step = 0;; ++step) {
    const double t = step * dt;
    if (phase == 1 && t > 5.0) break;  // never touched
    if (phase == 3 && t - phase_at > o.time_limit_s) break;
    Eigen::VectorXd q, qv;
    ReadJoints(d, &q, &qv);
    const control::Pose s = arm.BaseFromPalm(q) * hand_from_sensor;
    const control::Jacobian j = control::SensorJacobian(arm, q, hand_from_sensor);
    const Eigen::Matrix<double, 6, 1> sv = j * qv;
    flap.hinge = Eigen::Vector3d(d->xpos[3 * flap_body], d->xpos[3 * flap_body + 1],
                                 d->xpos[3 * flap_body + 2]);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) flap.rotation(a, b) = d->xmat[9 * flap_body + 3 * a + b];
    const double theta = d->qpos[hinge_q];
    const Eigen::Vector3d flap_w = flap.rotation.col(1) * d->qvel[hinge_v];
    const Eigen::Vector3d com(d->xipos[3 * flap_body], d->xipos[3 * flap_body + 1],
                              d->xipos[3 * flap_body + 2]);
    const SkinContact touch = Touch(g, s, sv.head<3>(), sv.tail<3>(), flap, flap_w, com);
    for (int i = 0; i < 3; ++i) {
      d->xfrc_applied[6 * flap_body + i] = -touch.force[i];
      d->xfrc_applied[6 * flap_body + 3 + i] = touch.torque[i];
    }
    for (std::size_t i = 0; i < 12; ++i) cycle_readings[i] += touch.readings[i];
    cycle_force += touch.normal_n;
    cycle_centroid += touch.centroid_s;

    const Eigen::Vector3d n = s.rotation.col(1), into = -flap.rotation.col(2);
    if (phase >= 2 && step % camera_every == 0) {
      // The camera's frame: the flap's normal as seen one frame ago, when not edge-on.
      const double cos_view = std::abs(last_true.dot(view));
      visible = cos_view > std::sin(o.edge_on_deg * kDeg);
      const double sigma = o.normal_noise_deg * kDeg / std::max(0.25, cos_view);
      Eigen::Vector3d measured = last_true;
      if (visible)
        measured =
            bias * (Eigen::AngleAxisd(sigma * noise(rng), RandomPerpendicular(last_true, &rng)) *
                    last_true);
      last_true = into;
      if (phase == 2) {
        // The flap at rest: its normal averaged over the hold, the angle's reference.
        if (visible) nf0 += measured, ++nf0_frames;
      } else {
        contact_history.push_back(last_contact);
        if (!filter.initialised()) {
          nf0 = nf0_frames > 0 ? nf0.normalized() : measured;
          filter.Initialise(0.0, sigma * sigma / std::max(1, nf0_frames));
        } else {
          // Eq. 6: the contact point's velocity, a least-squares line through its last frames.
          const std::size_t count = std::min<std::size_t>(contact_history.size(), 10);
          double rate = 0;
          if (count >= 3) {
            const double mid = 0.5 * static_cast<double>(count - 1);
            Eigen::Vector3d mean = Eigen::Vector3d::Zero(), slope = Eigen::Vector3d::Zero();
            for (std::size_t i = 0; i < count; ++i)
              mean += contact_history[contact_history.size() - count + i] / count;
            double spread = 0;
            for (std::size_t i = 0; i < count; ++i) {
              const double ti = static_cast<double>(i) - mid;
              slope += ti * (contact_history[contact_history.size() - count + i] - mean);
              spread += ti * ti;
            }
            rate = articulation::AngularVelocity(contact_history.back(),
                                                 slope / spread * o.camera_hz, k_est, h_est);
          }
          last_rate = rate;
          filter.Predict(rate, 1.0 / o.camera_hz);
          if (visible)
            filter.Update(articulation::SignedAngle(nf0, measured, k_est), sigma * sigma);
        }
        // The tracker's normal: the reference turned by the filtered angle (Rodrigues), seen or
        // not, so that eq. 3 sees no jump where the camera goes blind.
        nf = articulation::RotateAbout(nf0, k_est, filter.theta()).normalized();
      }
    }

    if (step % cycle == 0) {
      // The cycle's reading: the loads averaged over its steps, the bench gain, the noise.
      std::vector<double> readings(12);
      for (std::size_t i = 0; i < 12; ++i)
        readings[i] = std::max(0.0, gain * cycle_readings[i] / cycle + taxel_noise * noise(rng));
      const double true_force = cycle_force / cycle;
      const Eigen::Vector3d centroid =
          cycle_force > 0 ? Eigen::Vector3d(cycle_centroid / cycle_force) : Eigen::Vector3d::Zero();
      cycle_readings.fill(0);
      cycle_force = 0;
      cycle_centroid.setZero();
      const tactile::FingertipFeatures f =
          tactile::ExtractFingertipFeatures(g, readings, threshold);
      control::Twist v = control::Twist::Zero();
      Eigen::VectorXd error = Eigen::VectorXd::Zero(6);
      const Eigen::Vector3d centre(0, g.radius_m, 0);
      if (f.contact) {
        const Eigen::Vector3d df = o.target_force_n * Eigen::Vector3d::UnitY() - f.force;
        error << f.contact_m.x() - centre.x(), f.contact_m.z() - centre.z(), df.x(), df.y(), df.z(),
            0;
      } else {
        error[3] = o.target_force_n;  // no contact: on toward the flap
      }
      const double contact_err = true_force > 0 ? SkinDistance(centroid, g.radius_m) : NAN;
      if (phase == 1) {
        v[1] = 0.005;
        if (f.contact && f.force.norm() > 0.2 * o.target_force_n) {
          phase = 2;
          phase_at = t;
          r.contact_made = true;
        }
      } else if (phase == 2) {
        v = hold_servo.Step(error, control::Twist::Zero(), cycle * dt);
        if (t - phase_at > o.hold_s - 1.0) {
          hold_force.push_back(std::abs(true_force - o.target_force_n));
          if (true_force > 0) hold_contact.push_back(1000 * contact_err);
        }
        if (t - phase_at >= o.hold_s) {
          phase = 3;  // phase_at: the flip's start from here on
          phase_at = t;
          r.alignment_start_deg = AngleDeg(n, into);
        }
      } else {
        control::Twist external = control::Twist::Zero();
        external[1] = o.push_speed;  // the feed-forward: push along the pad's normal
        if (o.roll == FlipRoll::kVision && filter.initialised()) {
          // Eq. 3: w = k_Pv R_w^s (n x n_f), masked by P_vis = diag(0, 0, 0, 0, 0, 1).
          // The roll rate is capped (a large start misalignment would otherwise roll faster than
          // the arm follows, lifting the contact off).
          Eigen::Vector3d w = control::AlignNormalTwist(s, n, nf, o.kp_vision).tail<3>();
          if (o.rate_feedforward) w += last_rate * (s.rotation.transpose() * k_est);
          external[5] = std::clamp(w.z(), -o.max_roll_rate, o.max_roll_rate);
        }
        v = flip_servo.Step(error, external, cycle * dt);
        const double ts = t - phase_at;
        if (!f.contact) {
          ++r.lost_cycles;
          if (lost_since < 0) lost_since = t;
          if (t - lost_since > 1.0) break;  // the flap is gone
        } else {
          lost_since = -1;
        }
        const double align = AngleDeg(n, into);
        if (true_force > 0) contact_mm.push_back(1000 * contact_err);
        force.push_back(true_force);
        alignment.push_back(align);
        align_t.push_back(ts);
        if (!visible) {
          blind_align.push_back(align);
          r.blind_s += cycle * dt;
        }
        r.estimate_error_max_deg = std::max(r.estimate_error_max_deg, AngleDeg(nf, into));
        if (theta >= o.goal_deg * kDeg) {
          r.reached_goal = true;
          break;
        }
      }
      if (cycles++ % 5 == 0)
        r.trace.push_back({t, phase, theta / kDeg, true_force, f.force.norm(), 1000 * contact_err,
                           AngleDeg(n, into), n.dot(into), phase == 3 ? AngleDeg(nf, into) : 0.0,
                           visible, f.active});
      if (f.contact) last_contact = s * f.contact_m;
      q_dot = CommandTwist(arm, q, hand_from_sensor, v);
    }
    ServoJoints(q, qv, q_dot, dt, &q_des, d);
    mj_step(m, d);
  }
  r.final_flap_deg = d->qpos[hinge_q] / kDeg;
  r.hold_force_error_n = Mean(hold_force);
  r.hold_contact_mm = Mean(hold_contact);
  if (phase < 3) return r;
  for (FlipSample& sample : r.trace) sample.time_s -= phase_at;
  r.flip_s = align_t.empty() ? 0 : align_t.back();
  r.contact_mean_mm = Mean(contact_mm);
  r.contact_p95_mm = Percentile(contact_mm, 0.95);
  r.contact_max_mm =
      contact_mm.empty() ? 0 : *std::max_element(contact_mm.begin(), contact_mm.end());
  r.force_mean_n = Mean(force);
  r.force_min_n = force.empty() ? 0 : *std::min_element(force.begin(), force.end());
  r.force_max_n = force.empty() ? 0 : *std::max_element(force.begin(), force.end());
  // Aligned: from the last cycle above 5 deg on.
  std::size_t from = 0;
  for (std::size_t i = 0; i < alignment.size(); ++i)
    if (alignment[i] >= 5.0) from = i + 1;
  if (from < alignment.size()) {
    r.align_s = from == 0 ? 0.0 : align_t[from];
    const std::vector<double> after(alignment.begin() + static_cast<std::ptrdiff_t>(from),
                                    alignment.end());
    r.alignment_mean_deg = Mean(after);
    r.alignment_p95_deg = Percentile(after, 0.95);
    r.alignment_max_deg = *std::max_element(after.begin(), after.end());
  }
  r.blind_alignment_max_deg =
      blind_align.empty() ? 0 : *std::max_element(blind_align.begin(), blind_align.end());
  return r;
}

}  // namespace toolframe::sim
