// The control runtime: every analytic Jacobian against central differences, the tool-augmented
// kinematics from a tool file, the damped pseudo-inverse, the strict hierarchy's null-space
// property, the task types, and the relaxed avoidance's dynamic beta.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "control/random_q.h"
#include "toolframe/control/arm.h"
#include "toolframe/control/prioritized.h"
#include "toolframe/control/springs.h"
#include "toolframe/control/tasks.h"
#include "toolframe/control/tool_chain.h"
#include "toolframe/tool/tool_file.h"

namespace toolframe::control {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Central differences with step 1e-6 have truncation error ~1e-12 and rounding ~1e-10 here:
// analytic and numerical Jacobians agree to 1e-7 (a wrong column is off by O(0.1)).
constexpr double kJacobianTolerance = 1e-7;

using testing::RandomQ;

// The 6 x n numerical Jacobian of a pose function: linear rows from the origin's motion, angular
// rows from log(R(q + h) R(q - h)^T) / 2h.
template <typename F>
Jacobian Numerical(F pose, const Eigen::VectorXd& q) {
  const double h = 1e-6;
  Jacobian j(6, q.size());
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    Eigen::VectorXd a = q, b = q;
    a[i] += h;
    b[i] -= h;
    const Pose pa = pose(a), pb = pose(b);
    j.col(i).head<3>() = (pa.translation - pb.translation) / (2 * h);
    const Eigen::AngleAxisd w(pa.rotation * pb.rotation.transpose());
    j.col(i).tail<3>() = w.axis() * w.angle() / (2 * h);
  }
  return j;
}

Pose SomeTip() {
  // A drill bit 18 cm out of the palm, tilted 26 degrees (paper 1's rotated grasp).
  Pose t;
  t.rotation =
      Eigen::AngleAxisd(26 * kPi / 180, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  t.translation = Eigen::Vector3d(0.03, -0.02, 0.18);
  return t;
}

TEST(Arm, PalmAndPointJacobiansMatchNumericalDifferentiation) {
  std::mt19937 rng(7);
  const SerialArm arm = KukaLwr4();
  ASSERT_EQ(arm.dof(), 7);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = RandomQ(arm, rng);
    const Jacobian analytic = arm.PalmJacobian(q);
    const Jacobian numeric =
        Numerical([&](const Eigen::VectorXd& x) { return arm.BaseFromPalm(x); }, q);
    EXPECT_LT((analytic - numeric).cwiseAbs().maxCoeff(), kJacobianTolerance) << trial;
    // A point on link 3: only joints 0..3 move it.
    const std::vector<Pose> links = arm.BaseFromLinks(q);
    const Eigen::Vector3d local(0.05, 0.02, -0.1);
    const Jacobian jp = arm.PointJacobian(q, 3, links[3] * local);
    const Jacobian np = Numerical(
        [&](const Eigen::VectorXd& x) {
          Pose p = arm.BaseFromLinks(x)[3];
          p.translation = p * local;
          return p;
        },
        q);
    EXPECT_LT((jp.topRows<3>() - np.topRows<3>()).cwiseAbs().maxCoeff(), kJacobianTolerance);
    EXPECT_EQ(jp.rightCols(3).cwiseAbs().maxCoeff(), 0.0);
  }
}

TEST(Arm, KukaLwr4HasItsPublishedReachAndRefusesBadChains) {
  const SerialArm arm = KukaLwr4();
  // Stretched out (q = 0) the flange is straight above the base: 0.3105 + 0.4 + 0.39 + 0.078 m.
  const Pose p = arm.BaseFromPalm(Eigen::VectorXd::Zero(7));
  EXPECT_NEAR(p.translation.z(), 1.1785, 1e-12);
  EXPECT_NEAR(p.translation.head<2>().norm(), 0.0, 1e-12);
  EXPECT_THROW(SerialArm({}, Pose{}), std::invalid_argument);
  ChainJoint bad;
  bad.lower = 1, bad.upper = 0;
  EXPECT_THROW(SerialArm({bad}, Pose{}), std::invalid_argument);
  EXPECT_THROW(arm.BaseFromPalm(Eigen::VectorXd::Zero(6)), std::invalid_argument);
}

TEST(ToolChain, TipPoseIsEq2AndItsJacobiansMatchNumericalDifferentiation) {
  std::mt19937 rng(8);
  const SerialArm arm = KukaLwr4();
  const ToolChain chain(arm, SomeTip());
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = RandomQ(arm, rng);
    // Eq. (2): D = D^P T (1e-12: double rounding of one product).
    const Pose d = chain.BaseFromTip(q), dp = arm.BaseFromPalm(q) * SomeTip();
    EXPECT_LT((d.translation - dp.translation).norm(), 1e-12);
    const Jacobian numeric =
        Numerical([&](const Eigen::VectorXd& x) { return chain.BaseFromTip(x); }, q);
    EXPECT_LT((chain.TipJacobian(q) - numeric).cwiseAbs().maxCoeff(), kJacobianTolerance);
    // Eqs. (3)-(4): the position rows are sum_j dD^P_ij/dq_k b_j with b = T (0 0 0 1)^T.
    EXPECT_LT((chain.TipPositionJacobian(q) - numeric.topRows<3>()).cwiseAbs().maxCoeff(),
              kJacobianTolerance);
  }
}

tool::ToolFrame FlapTool() {
  tool::ToolFrame t =
      tool::MakeToolFrame("wiper", "hand", "flap_contact",
                          Rigid3(Eigen::Quaterniond::Identity(), {0.15, 0, 0.05}), "flap");
  t.quality.usable = true;
  tool::Joint j;
  j.type = "revolute";
  j.axis_in_parent = Eigen::Vector3d(0, 1, 0);
  j.point_in_parent_m = Eigen::Vector3d(0.1, 0, 0.045);
  j.child_frame = "flap";
  t.joints.push_back(j);
  return t;
}

TEST(ToolChain, AnArticulatedToolExtendsTheChainByItsJoint) {
  std::mt19937 rng(9);
  const SerialArm arm = KukaLwr4();
  const tool::ToolFrame tool = FlapTool();
  const ToolChain chain(arm, tool, 0);
  ASSERT_EQ(chain.dof(), 8);
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::VectorXd q(8);
    q << RandomQ(arm, rng), 0.7 * (trial - 5) / 5.0;
    const Jacobian numeric =
        Numerical([&](const Eigen::VectorXd& x) { return chain.BaseFromTip(x); }, q);
    EXPECT_LT((chain.TipJacobian(q) - numeric).cwiseAbs().maxCoeff(), kJacobianTolerance);
    // The tool file's own ParentFromJointChild at that angle gives the same frame (1e-12).
    tool::ToolFrame at = tool;
    at.joints[0].angle_rad = q[7];
    const Pose expected =
        arm.BaseFromPalm(q.head(7)) * ToPose(tool::ParentFromJointChild(at, at.joints[0]));
    EXPECT_LT((chain.BaseFromTip(q).translation - expected.translation).norm(), 1e-12);
  }
  tool::ToolFrame unusable = tool;
  unusable.quality.usable = false;
  unusable.quality.reason = "the flap never turned";
  EXPECT_THROW(ToolChain(arm, unusable), std::invalid_argument);
  EXPECT_THROW(ToolChain(arm, tool, 1), std::invalid_argument);
}

TEST(Prioritized, DampedPseudoInverseIsExactAwayFromSingularitiesAndBoundedAtThem) {
  std::mt19937 rng(10);
  std::normal_distribution<double> n(0, 1);
  Eigen::MatrixXd j(3, 7);
  for (Eigen::Index i = 0; i < j.size(); ++i) j.data()[i] = n(rng);
  // Regular: the Moore-Penrose inverse (1e-10: SVD rounding).
  const Eigen::MatrixXd mp = j.completeOrthogonalDecomposition().pseudoInverse();
  EXPECT_LT((DampedPseudoInverse(j) - mp).cwiseAbs().maxCoeff(), 1e-10);
  // Near-singular (one singular value 1e-6): the plain inverse blows up to 1e6, the damped one
  // stays below 1 / (2 lambda_max) = 10.
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(j, Eigen::ComputeThinU | Eigen::ComputeThinV);
  Eigen::Vector3d s = svd.singularValues();
  s[2] = 1e-6;
  const Eigen::MatrixXd near = svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();
  EXPECT_GT(near.completeOrthogonalDecomposition().pseudoInverse().norm(), 1e5);
  EXPECT_LT(DampedPseudoInverse(near).norm(), 10.0 + 1.0);
}

TEST(Prioritized, ALowerTaskNeverMovesAHigherOne) {
  std::mt19937 rng(11);
  const SerialArm arm = KukaLwr4();
  const ToolChain chain(arm, SomeTip());
  int regular = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = RandomQ(arm, rng);
    const Task tip = TipPositionTask(
        chain, q, chain.BaseFromTip(q).translation + Eigen::Vector3d(0.05, -0.02, 0.03), 1.0, 1.0);
    const Task axis = AxisAlignmentTask(chain, q, Eigen::Vector3d::UnitZ(),
                                        Eigen::Vector3d(0.2, 0.1, -1).normalized(), 1.0);
    Task limits{"joint limits", Eigen::MatrixXd::Identity(7, 7),
                -JointLimitGradient(q, arm.limits(), 2)};
    const PrioritizedResult one = SolvePrioritized({tip}, 7);
    const PrioritizedResult three = SolvePrioritized({tip, axis, limits}, 7);
    // The tip task is met exactly with or without the lower tasks (1e-9 m/s of 0.06 m/s),
    // unless the configuration is singular for it (then the damping leaves a residual).
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(tip.jacobian);
    if (svd.singularValues().minCoeff() < 0.02) continue;
    ++regular;
    EXPECT_LT(one.residuals[0], 1e-9);
    EXPECT_LT(three.residuals[0], 1e-9) << trial;
    // The axis task (2 DOF) fits in the tip task's 4-dimensional null space: met too.
    EXPECT_LT(three.residuals[1], 1e-6) << trial;
    // And the joint-limit gradient only moves within what is left: J_tip and J_axis see none of
    // its contribution.
    const PrioritizedResult two = SolvePrioritized({tip, axis}, 7);
    const Eigen::VectorXd extra = three.q_dot - two.q_dot;
    EXPECT_LT((tip.jacobian * extra).norm(), 1e-9);
    EXPECT_LT((axis.jacobian * extra).norm(), 1e-9);
  }
  EXPECT_GE(regular, 15);  // most random configurations are regular for the tip task
  // Size mismatches are refused.
  EXPECT_THROW(
      SolvePrioritized({Task{"bad", Eigen::MatrixXd::Zero(3, 6), Eigen::VectorXd::Zero(3)}}, 7),
      std::invalid_argument);
}

TEST(Tasks, DistanceAndAxisTasksHaveTheJacobiansOfTheirVariables) {
  std::mt19937 rng(12);
  const SerialArm arm = KukaLwr4();
  const ToolChain chain(arm, SomeTip());
  const Eigen::Vector3d goal(0.4, 0.2, 0.5);
  const double h = 1e-6;
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = RandomQ(arm, rng);
    const Task d = DistanceTask(chain, q, goal, 0.1, 1.0);
    const Task a =
        AxisAlignmentTask(chain, q, Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(), 1.0);
    for (int i = 0; i < 7; ++i) {
      Eigen::VectorXd qa = q, qb = q;
      qa[i] += h;
      qb[i] -= h;
      const double dn = ((chain.BaseFromTip(qa).translation - goal).norm() -
                         (chain.BaseFromTip(qb).translation - goal).norm()) /
                        (2 * h);
      EXPECT_NEAR(d.jacobian(0, i), dn, kJacobianTolerance);
      const Eigen::Vector3d an =
          (chain.BaseFromTip(qa).rotation.col(2) - chain.BaseFromTip(qb).rotation.col(2)) / (2 * h);
      EXPECT_LT((a.jacobian.col(i) - an).norm(), kJacobianTolerance);
    }
  }
}

TEST(Tasks, JointLimitAndCollisionGradientsMatchTheirCosts) {
  std::mt19937 rng(13);
  const SerialArm arm = KukaLwr4();
  const double h = 1e-6;
  for (int p : {2, 4}) {
    const Eigen::VectorXd q = RandomQ(arm, rng);
    const Eigen::VectorXd g = JointLimitGradient(q, arm.limits(), p);
    for (int i = 0; i < 7; ++i) {
      Eigen::VectorXd qa = q, qb = q;
      qa[i] += h;
      qb[i] -= h;
      EXPECT_NEAR(
          g[i],
          (JointLimitCost(qa, arm.limits(), p) - JointLimitCost(qb, arm.limits(), p)) / (2 * h),
          1e-6);
    }
  }
  EXPECT_THROW(JointLimitCost(Eigen::VectorXd::Zero(7), arm.limits(), 3), std::invalid_argument);
  // The forearm (link 3 to link 5) as a 6 cm capsule against a fixed 5 cm sphere obstacle: the
  // analytic gradient of eq. (7) against the cost's central differences (1e-5 of gradients ~1).
  const Capsule obstacle{Eigen::Vector3d(0.35, 0.1, 0.7), Eigen::Vector3d(0.35, 0.1, 0.7), 0.05};
  auto forearm = [&](const Eigen::VectorXd& x) {
    const std::vector<Pose> l = arm.BaseFromLinks(x);
    return Capsule{l[3].translation, l[5].translation, 0.06};
  };
  int active = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::VectorXd q = RandomQ(arm, rng);
    const ClosestPair pair = Closest(forearm(q), obstacle);
    if (pair.distance >= 0.3 || pair.distance <= 0.0) continue;
    ++active;
    // p1 lies on the segment between links 3 and 5: a point of link 4's frame... its motion is
    // that of the segment's point, moved by joints 0..4 (link 5's origin does not move with
    // joint 5).
    const Jacobian j1 = arm.PointJacobian(q, 4, pair.p1);
    const Eigen::VectorXd g =
        CollisionGradient(pair, j1.topRows<3>(), Eigen::MatrixXd::Zero(3, 7), 0.3, 1.0);
    for (int i = 0; i < 7; ++i) {
      Eigen::VectorXd qa = q, qb = q;
      qa[i] += h;
      qb[i] -= h;
      const double num = (CollisionCost(Closest(forearm(qa), obstacle), 0.3, 1.0) -
                          CollisionCost(Closest(forearm(qb), obstacle), 0.3, 1.0)) /
                         (2 * h);
      EXPECT_NEAR(g[i], num, 1e-5) << trial << " joint " << i;
    }
  }
  EXPECT_GT(active, 3);  // the case is exercised
}

TEST(Tasks, CapsuleClosestPointsAndDistances) {
  // Crossing segments 1 m apart along z, radii 0.1 and 0.2: surface distance 0.7 (exact).
  const ClosestPair c = Closest({{-1, 0, 0}, {1, 0, 0}, 0.1}, {{0, -1, 1}, {0, 1, 1}, 0.2});
  EXPECT_NEAR(c.distance, 0.7, 1e-12);
  EXPECT_LT((c.p1 - Eigen::Vector3d(0, 0, 0)).norm(), 1e-12);
  EXPECT_LT((c.p2 - Eigen::Vector3d(0, 0, 1)).norm(), 1e-12);
  // Sphere to segment end: the end is the closest point.
  const ClosestPair e = Closest({{0, 0, 0}, {1, 0, 0}, 0.0}, {{2, 0, 0}, {2, 0, 0}, 0.5});
  EXPECT_NEAR(e.distance, 0.5, 1e-12);
  // Parallel segments.
  const ClosestPair p = Closest({{0, 0, 0}, {1, 0, 0}, 0.0}, {{0.5, 1, 0}, {2, 1, 0}, 0.0});
  EXPECT_NEAR(p.distance, 1.0, 1e-12);
}

TEST(Prioritized, RelaxedAvoidanceKeepsTheGoalMotionDominantWithDynamicBeta) {
  std::mt19937 rng(14);
  std::normal_distribution<double> n(0, 1);
  Eigen::MatrixXd j(3, 7);
  for (Eigen::Index i = 0; i < j.size(); ++i) j.data()[i] = n(rng);
  Eigen::VectorXd x_dot(3), grad(7);
  x_dot << 0.1, 0, 0;
  for (int i = 0; i < 7; ++i) grad[i] = n(rng);
  const Eigen::VectorXd none = Eigen::VectorXd::Zero(7);
  RelaxedOptions o;
  o.beta_max = 1.0;
  o.epsilon = 0.02;
  const RelaxedResult r = SolveRelaxed(j, x_dot, grad, none, o);
  // Eq. (10): |x_dot| - epsilon >= beta |x_dot_ca| (1e-12: the equality case).
  EXPECT_GE(x_dot.norm() - o.epsilon + 1e-12, r.beta * (j * grad).norm());
  EXPECT_GE(r.beta, 0.0);
  EXPECT_LE(r.beta, 1.0);
  // The task-space motion is the goal's minus beta times the avoidance's (eq. 8 with N J^+ = 0;
  // 1e-9: the pseudo-inverse's rounding).
  EXPECT_LT((j * r.q_dot - (x_dot - r.beta * (j * grad))).norm(), 1e-9);
  // Without the adaptation beta stays at its maximum.
  o.dynamic = false;
  EXPECT_EQ(SolveRelaxed(j, x_dot, grad, none, o).beta, 1.0);
}

TEST(Prioritized, JointVelocityClampKeepsTheDirection) {
  Eigen::VectorXd v(3);
  v << 2.0, -1.0, 0.5;
  Eigen::VectorXd limit = Eigen::VectorXd::Constant(3, 1.0);
  EXPECT_DOUBLE_EQ(ClampJointVelocity(&v, limit), 0.5);
  EXPECT_DOUBLE_EQ(v[0], 1.0);
  EXPECT_DOUBLE_EQ(v[1], -0.5);
}

TEST(Tasks, ImpedanceTorqueIsJTransposeF) {
  Eigen::MatrixXd j(3, 2);
  j << 1, 0, 0, 1, 1, 1;
  const Eigen::VectorXd tau =
      ImpedanceTorque(j, Eigen::Vector3d(0.01, 0, 0), Eigen::Vector3d(0, 0, 0.1), 100, 5);
  // f = (1, 0, -0.5): tau = J^T f = (0.5, -0.5).
  EXPECT_NEAR(tau[0], 0.5, 1e-12);
  EXPECT_NEAR(tau[1], -0.5, 1e-12);
}

}  // namespace
}  // namespace toolframe::control

namespace toolframe::control {
namespace {

TEST(Springs, TheReestimateIsTheRaysPointNearestTheEstimate) {
  // A ray along x from (0, 0, 1): the estimate (0.3, 0.2, 1.1) re-estimates to (0.3, 0, 1) (exact).
  const Eigen::Vector3d v = ReestimateOnRay({0.3, 0.2, 1.1}, {0, 0, 1}, {2, 0, 0});
  EXPECT_LT((v - Eigen::Vector3d(0.3, 0, 1)).norm(), 1e-15);
  // Behind the camera: the ray's origin.
  EXPECT_LT((ReestimateOnRay({-1, 0, 1}, {0, 0, 1}, {1, 0, 0}) - Eigen::Vector3d(0, 0, 1)).norm(),
            1e-15);
  EXPECT_THROW(ReestimateOnRay({0, 0, 0}, {0, 0, 0}, {0, 0, 0}), std::invalid_argument);
}

TEST(Springs, WrenchIsForceAndMomentAndTheStepIsJTransposeWithWristGains) {
  // A 1 N pull along y at (0.1, 0, 0): moment 0.1 N m about z (exact).
  const Eigen::Matrix<double, 6, 1> w = SpringWrench({0.1, 0, 0}, {0, 1, 0});
  EXPECT_NEAR(w[1], 1.0, 1e-15);
  EXPECT_NEAR(w[5], 0.1, 1e-15);
  EXPECT_NEAR(w.segment<2>(3).norm(), 0.0, 1e-15);
  // In the base frame turned 90 degrees about z: force along -x, moment still about z.
  const Eigen::Matrix3d rz =
      Eigen::AngleAxisd(3.14159265358979323846 / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix<double, 6, 1> wb = ToBase(rz, w);
  EXPECT_NEAR(wb[0], -1.0, 1e-15);
  EXPECT_NEAR(wb[5], 0.1, 1e-15);
  // Eqs. (7)-(8): the arm joints take the arm gains, the last three the wrist gains.
  std::mt19937 rng(15);
  const SerialArm arm = KukaLwr4();
  const Eigen::VectorXd q = testing::RandomQ(arm, rng);
  const Jacobian j = arm.PalmJacobian(q);
  SpringGains g;
  g.tip_arm = 2, g.hand_arm = 0, g.tip_wrist = 5, g.hand_wrist = 0;
  const Eigen::VectorXd step = SpringStep(j, wb, Eigen::Matrix<double, 6, 1>::Zero(), g);
  const Eigen::VectorXd jt = j.transpose() * wb;
  EXPECT_LT((step.head(4) - 2 * jt.head(4)).norm(), 1e-12);
  EXPECT_LT((step.tail(3) - 5 * jt.tail(3)).norm(), 1e-12);
  // A small step along J^T f does not increase the spring's energy (the pull shrinks).
  g.tip_wrist = 2;
  const Pose p0 = arm.BaseFromPalm(q);
  const Eigen::Vector3d target = p0.translation + Eigen::Vector3d(0.05, -0.02, 0.03);
  const auto f = ToBase(Eigen::Matrix3d::Identity(),
                        SpringWrench(Eigen::Vector3d::Zero(), target - p0.translation));
  const Eigen::VectorXd dq = 1e-3 * SpringStep(j, f, Eigen::Matrix<double, 6, 1>::Zero(), g);
  EXPECT_LT((arm.BaseFromPalm(q + dq).translation - target).norm(),
            (p0.translation - target).norm());
}

}  // namespace
}  // namespace toolframe::control
