// The runtime's tactile pieces: the inverted sensor Jacobians' signs against contact geometry,
// the adjoint, the PID, the sensor-twist task, and the learned map of paper 1 sec. 5 (PCA, OLS,
// the closed loop of eq. 10, slip, the file).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>

#include "common/test_util.h"
#include "control/random_q.h"
#include "toolframe/control/arm.h"
#include "toolframe/control/tactile_map.h"
#include "toolframe/control/tactile_servo.h"
#include "toolframe/core/error.h"

namespace toolframe::control {
namespace {

// Rodrigues' rotation of a small twist's angular part, for moving a frame by w dt.
Eigen::Matrix3d Exp(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

// A flat sensor (frame: z toward the object) touching a sphere: the contact on the sensor is the
// foot of the perpendicular from the sphere's centre to the sensor plane, in sensor coordinates.
Eigen::Vector2d ContactOnSensor(const Pose& world_from_sensor, const Eigen::Vector3d& centre) {
  const Eigen::Vector3d c = world_from_sensor.Inverse() * centre;
  return c.head<2>();
}

TEST(TactileServo, RollingMovesTheContactTowardTheCentre) {
  // A sphere of 5 cm radius under the sensor, the contact 1 cm off centre along x, then along y.
  // One cycle of eq. (15)'s rolling rows alone (P = diag(0, 0, 0, 1, 1, 0)) turns the sensor
  // about its own origin by 0.01 rad: the contact must move toward the centre on both axes
  // (with eq. 15's printed +1 for w_x it moves away along y). Exact geometry; the moves are
  // ~0.5 mm, far above rounding.
  const Eigen::Matrix<double, 6, 4> j = FlatArrayInverseJacobian();
  for (int axis = 0; axis < 2; ++axis) {
    Eigen::Vector3d centre(0, 0, 0.05);  // sensor z points to the object
    centre[axis] = 0.01;
    const Pose sensor;  // world = sensor at the start
    Eigen::Vector4d df = Eigen::Vector4d::Zero();
    df[axis] = ContactOnSensor(sensor, centre)[axis];  // x - x* with x* = 0
    Twist v = j * df;
    v.head<3>().setZero();
    v[5] = 0;
    const Pose moved{Exp(v.tail<3>() * 1.0), Eigen::Vector3d::Zero()};
    const Eigen::Vector2d after = ContactOnSensor(moved, centre);
    EXPECT_LT(std::abs(after[axis]), 0.01 - 1e-4) << "axis " << axis << ": " << after.transpose();
  }
}

TEST(TactileServo, SlidingTurningAndPressingReduceTheirErrors) {
  // Sliding: the contact at x = +1 cm; the sensor moving along +x by 2 mm sees it at 8 mm.
  // Force: below the target, the sensor moves along +z (toward the object). Turning: an edge at
  // +0.2 rad seen after a turn of +0.05 rad about z is at 0.15 rad.
  const Eigen::Matrix<double, 6, 4> j = FlatArrayInverseJacobian();
  const Twist slide = j * Eigen::Vector4d(0.01, 0, 0, 0);
  EXPECT_GT(slide[0], 0);
  const Twist press = j * Eigen::Vector4d(0, 0, 0.5, 0);
  EXPECT_GT(press[2], 0);
  const Twist turn = j * Eigen::Vector4d(0, 0, 0, 0.2);
  ASSERT_GT(turn[5], 0);
  const Eigen::Vector3d edge_world(std::cos(0.2), std::sin(0.2), 0);
  const Eigen::Vector3d seen = Exp(Eigen::Vector3d(0, 0, 0.05)).transpose() * edge_world;
  EXPECT_NEAR(std::atan2(seen.y(), seen.x()), 0.15, 1e-12);
}

TEST(TactileServo, WrapHalfPiAndTheFingertipMatrixAsPrinted) {
  EXPECT_NEAR(WrapHalfPi(M_PI / 2 + 0.1), -M_PI / 2 + 0.1, 1e-12);
  EXPECT_NEAR(WrapHalfPi(-M_PI / 2), M_PI / 2, 1e-12);
  EXPECT_NEAR(WrapHalfPi(3 * M_PI + 0.3), 0.3, 1e-12);
  const Eigen::Matrix<double, 6, 6> f = FingertipInverseJacobian();
  EXPECT_EQ(f.row(0), (Eigen::Matrix<double, 1, 6>() << 1, 0, 1, 0, 0, 0).finished());
  EXPECT_EQ(f.row(5), (Eigen::Matrix<double, 1, 6>() << -1, 0, 0, 0, 0, 0).finished());
  EXPECT_EQ(f.cwiseAbs().sum(), 8.0);
}

// Eq. (3) integrated: a sensor whose normal starts 60 degrees from the target (a random sensor
// pose and target, seeded) ends aligned with it, and the angle falls monotonically; the printed
// direction n x n_f is what turns n toward n_f. Tolerance 1e-3 rad after 10 s at gain 2 (the angle
// decays about as exp(-2 t): 1e-9 would be reached; the Euler steps of 1 ms leave ~1e-6).
TEST(TactileServo, AlignNormalTwistTurnsTheNormalOntoTheTarget) {
  std::mt19937 rng(31);
  std::normal_distribution<double> g(0.0, 1.0);
  Pose s;
  s.rotation = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
  const Eigen::Vector3d axis_in_sensor = Eigen::Vector3d::UnitY();  // the pad's normal
  const Eigen::Vector3d start = s.rotation * axis_in_sensor;
  const Eigen::Vector3d target = Eigen::AngleAxisd(M_PI / 3, start.unitOrthogonal()) * start;
  double last = M_PI;
  for (int i = 0; i < 10000; ++i) {
    const Eigen::Vector3d n = s.rotation * axis_in_sensor;
    // atan2, not acos: acos near 1 carries ~1e-8 of rounding; monotonic within 1e-10.
    const double angle = std::atan2(n.cross(target).norm(), n.dot(target));
    ASSERT_LE(angle, last + 1e-10) << "step " << i;
    last = angle;
    const Twist v = AlignNormalTwist(s, n, target, 2.0);
    EXPECT_EQ(v.head<3>().norm(), 0.0);
    s.rotation = s.rotation * Exp(v.tail<3>() * 0.001);  // the twist is in the sensor frame
  }
  EXPECT_LT(last, 1e-3);
}

TEST(TactileServo, AdjointMovesATwistLikeTheRigidMotionDoes) {
  // A frame turning and translating in the sensor frame: the base-frame velocity of any point P
  // fixed to it, from Ad's spatial twist (v + w x P), equals R (v_s + w_s x P_s). Tolerance 1e-12
  // (double rounding of a few products).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  const Pose t{Exp(Eigen::Vector3d(u(rng), u(rng), u(rng))),
               Eigen::Vector3d(u(rng), u(rng), u(rng))};
  Twist vs;
  for (int i = 0; i < 6; ++i) vs[i] = u(rng);
  const Twist spatial = Adjoint(t) * vs;
  const Eigen::Vector3d p_s(u(rng), u(rng), u(rng));
  const Eigen::Vector3d p = t * p_s;
  const Eigen::Vector3d expected = t.rotation * (vs.head<3>() + vs.tail<3>().cross(p_s));
  EXPECT_LT((spatial.head<3>() + spatial.tail<3>().cross(p) - expected).norm(), 1e-12);
  EXPECT_LT((spatial.tail<3>() - t.rotation * vs.tail<3>()).norm(), 1e-12);
}

TEST(TactileServo, PidIntegratesDifferencesAndProjects) {
  // Kp 2, Ki 10, Kd 1 on a constant error 0.1 for 3 cycles of 4 ms: u = 0.2 + 10 * 0.1 * 0.004 k
  // + 0 (no change after the first cycle, no kick on it). Exact arithmetic to 1e-12.
  TactileServoOptions o;
  o.kp = Eigen::Vector4d::Constant(2);
  o.ki = Eigen::Vector4d::Constant(10);
  o.kd = Eigen::Vector4d::Constant(1);
  o.projector << 1, 1, 1, 0, 0, 0;  // paper 4 sec. 4.1: position and force
  TactileServo servo(o);
  Twist ext = Twist::Zero();
  ext[1] = 0.01;  // sec. 4.4's guidance along y
  Twist v;
  for (int k = 1; k <= 3; ++k) {
    v = servo.Step(Eigen::Vector4d(0.1, 0, 0, 0.3), ext, 0.004);
    EXPECT_NEAR(v[0], 0.2 + 10 * 0.1 * 0.004 * k, 1e-12);
  }
  EXPECT_NEAR(v[1], 0.01, 1e-15);
  EXPECT_EQ(v[4], 0.0);  // rolling off
  EXPECT_EQ(v[5], 0.0);  // turning off although dalpha != 0
  Pid pid(Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 1), Eigen::Vector2d(0, 1));
  pid.integral_limit = Eigen::Vector2d(0.05, 0.05);
  Eigen::VectorXd u = pid.Step(Eigen::Vector2d(1, 0), 0.1);
  EXPECT_NEAR(u[0], 0.05, 1e-15);  // clamped integral
  u = pid.Step(Eigen::Vector2d(1, 0.5), 0.1);
  EXPECT_NEAR(u[1], 0.05 + 0.5, 1e-15);  // integral 0.05 plus the difference 0.5
  EXPECT_THROW(pid.Step(Eigen::Vector3d(1, 1, 1), 0.1), std::invalid_argument);
}

TEST(TactileServo, SensorTwistTaskMovesTheSensorAsAsked) {
  // On the LWR at random configurations, q_dot = J^+ x_dot from the task, integrated over 1 ms:
  // the sensor (10 cm out of the palm, turned) moves by the twist: its origin by R v dt, its
  // frame by R w dt, to first order (tolerance 1e-6 of a 1e-4 move: the second-order terms).
  const SerialArm arm = KukaLwr4();
  std::mt19937 rng(11);
  const Pose hand_from_sensor{Exp(Eigen::Vector3d(0.3, -0.2, 0.1)), Eigen::Vector3d(0, 0.02, 0.1)};
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = testing::RandomQ(arm, rng);
    Twist vs;
    vs << 0.05, -0.02, 0.03, 0.1, 0.2, -0.1;
    const Task task = SensorTwistTask(arm, q, hand_from_sensor, vs);
    const Eigen::VectorXd q_dot =
        task.jacobian.completeOrthogonalDecomposition().solve(task.velocity);
    const double dt = 1e-3;
    const Pose before = arm.BaseFromPalm(q) * hand_from_sensor;
    const Pose after = arm.BaseFromPalm(q + q_dot * dt) * hand_from_sensor;
    const Eigen::Vector3d dp = after.translation - before.translation;
    EXPECT_LT((dp - before.rotation * vs.head<3>() * dt).norm(), 1e-6);
    const Eigen::AngleAxisd turn(after.rotation * before.rotation.transpose());
    EXPECT_LT((turn.angle() * turn.axis() - before.rotation * vs.tail<3>() * dt).norm(), 1e-6);
  }
}

// Paper 1 sec. 5's exploration: 8 force sensors, some touched by the pencil (a lever: each reads
// a fixed share of the tip force), others only noise; the tip force grows linearly as the hand
// descends below the surface (a spring), probing sinusoidally over 3 periods, 60 samples.
struct Probe {
  Eigen::MatrixXd readings, actions;
};
Probe Explore(std::mt19937* rng, const Eigen::VectorXd& share, double surface_z, double noise) {
  std::normal_distribution<double> n(0, noise);
  Probe p;
  p.readings.resize(60, 8);
  p.actions.resize(60, 1);
  for (int t = 0; t < 60; ++t) {
    const double z = surface_z - 0.002 - 0.0015 * std::sin(2 * M_PI * 3 * t / 60.0);
    const double force = std::max(0.0, 800.0 * (surface_z - z));  // N, 800 N/m
    p.actions(t, 0) = z;
    for (int i = 0; i < 8; ++i) p.readings(t, i) = share[i] * force + 0.2 + n(*rng);
  }
  return p;
}

TEST(TactileMap, LearnsTheLeverAndHoldsTheForceOnANewSlope) {
  std::mt19937 rng(3);
  Eigen::VectorXd share(8);
  share << 0.5, 0.3, 0, 0, 0.15, 0.05, 0, 0;  // four sensors never touched
  const Probe p = Explore(&rng, share, 0.10, 0.01);
  const TactileMap map = LearnTactileMap(p.readings, p.actions);
  // The first component is the lever's direction (|cos| > 0.999: the noise is 0.01 N against a
  // force range of ~2.4 N), the untouched sensors get weights below 0.02.
  EXPECT_GT(std::abs(map.projection.row(0).dot(share.normalized().transpose())), 0.999);
  for (int i : {2, 3, 6, 7}) EXPECT_LT(std::abs(map.projection(0, i)), 0.02);
  EXPECT_GT(map.fit_r2, 0.99);
  // J: dx/dz = -800 |share| (the state grows as the hand goes down): within 2 %.
  EXPECT_NEAR(map.jacobian(0, 0), -800.0 * share.norm(), 0.02 * 800.0 * share.norm());
  // Eq. (10) in closed loop while the surface rises 0.1 mm per step for 30 steps (a slope): with
  // J exact the loop is deadbeat, each step cancelling the previous force error, so the error is
  // one step's rise (0.1 mm x 800 N/m = 0.08 N) plus the noise (0.01 N per sensor, ~0.02 N in
  // force): tolerance 0.08 + 0.1 N.
  const double mean_force = 800.0 * 0.002;
  std::normal_distribution<double> n(0, 0.01);
  Eigen::VectorXd a(1);
  a << 0.10 - 0.002;
  double surface = 0.10;
  for (int k = 0; k < 30; ++k) {
    surface += 0.0001;  // 0.1 mm per step
    const double force = std::max(0.0, 800.0 * (surface - a[0]));
    Eigen::VectorXd s(8);
    for (int i = 0; i < 8; ++i) s[i] = share[i] * force + 0.2 + n(rng);
    EXPECT_FALSE(Slipping(map, s)) << k;
    a = NextAction(map, a, s);
    EXPECT_NEAR(force, mean_force, 0.1 + 800.0 * 0.0001) << k;
  }
  // A slip moves the pencil onto the other sensors: the reading leaves the learned line.
  Eigen::VectorXd slipped(8);
  slipped << 0.05, 0.05, 0.4, 0.3, 0, 0, 0.1, 0.1;
  EXPECT_TRUE(Slipping(map, slipped * mean_force + Eigen::VectorXd::Constant(8, 0.2)));
}

TEST(TactileMap, RefusesWhatCannotBeLearnedAndRoundTripsItsFile) {
  std::mt19937 rng(5);
  Eigen::VectorXd share = Eigen::VectorXd::Constant(8, 0.1);
  Probe p = Explore(&rng, share, 0.1, 0.01);
  EXPECT_THROW(LearnTactileMap(p.readings.topRows(9), p.actions.topRows(9)), std::invalid_argument);
  Eigen::MatrixXd still = Eigen::MatrixXd::Constant(60, 1, 0.1);
  EXPECT_THROW(LearnTactileMap(p.readings, still), std::invalid_argument);
  Eigen::MatrixXd bad = p.readings;
  bad(3, 2) = std::nan("");
  EXPECT_THROW(LearnTactileMap(bad, p.actions), std::invalid_argument);
  TactileMapOptions o;
  o.components = 9;
  EXPECT_THROW(LearnTactileMap(p.readings, p.actions, o), std::invalid_argument);

  const TactileMap map = LearnTactileMap(p.readings, p.actions);
  toolframe::testing::TempDir dir;
  const auto path = dir.path() / "map.json";
  WriteTactileMap(map, path);
  const TactileMap back = ReadTactileMap(path);
  // The file keeps 17 significant digits (nlohmann's round trip): equal to 1e-15 relative.
  EXPECT_LT((back.projection - map.projection).norm(), 1e-14);
  EXPECT_LT((back.jacobian - map.jacobian).norm(), 1e-12 * map.jacobian.norm());
  EXPECT_DOUBLE_EQ(back.slip_threshold, map.slip_threshold);
  // A broken file names the field.
  nlohmann::json j = nlohmann::json::parse(std::ifstream(path));
  j["projection"][0][0] = 5.0;
  std::ofstream(path) << j.dump();
  try {
    ReadTactileMap(path);
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.pointer(), "/projection");
    EXPECT_NE(e.reason().find("orthonormal"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace toolframe::control
