// The control runtime's adapters and shipped arm models: robots/kuka_lwr4.urdf through KDL and
// robots/kuka_lwr4.xml through MuJoCo give the same kinematics as control::KukaLwr4() (three
// descriptions of one arm, written by scripts/make_robot_models.py from one table).
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "control/random_q.h"
#include "toolframe/control/arm.h"
#include "toolframe/control_kdl/kdl_arm.h"
#include "toolframe/core/error.h"
#include "toolframe/sim/mujoco_arm.h"
#include "toolframe/sim/scene.h"

namespace toolframe::control {
namespace {

const std::filesystem::path kRobots = std::filesystem::path(TOOLFRAME_SOURCE_DIR) / "robots";

// The files write 10 significant digits (pi/2 as 1.570796327, 3e-10 off): poses agree to 1e-8 m
// and 1e-8 rad over the 1.2 m arm, Jacobians to 1e-8.
constexpr double kTolerance = 1e-8;

using testing::RandomQ;

TEST(KdlArm, TheShippedUrdfIsTheLwr4) {
  const KdlArm kdl(kRobots / "kuka_lwr4.urdf", "base", "flange");
  const SerialArm dh = KukaLwr4();
  ASSERT_EQ(kdl.dof(), 7);
  EXPECT_LT((kdl.limits().lower - dh.limits().lower).cwiseAbs().maxCoeff(), kTolerance);
  EXPECT_LT((kdl.limits().upper - dh.limits().upper).cwiseAbs().maxCoeff(), kTolerance);
  EXPECT_LT((kdl.limits().velocity - dh.limits().velocity).cwiseAbs().maxCoeff(), kTolerance);
  std::mt19937 rng(21);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = RandomQ(dh, rng);
    const Pose a = kdl.BaseFromPalm(q), b = dh.BaseFromPalm(q);
    EXPECT_LT((a.translation - b.translation).norm(), kTolerance);
    EXPECT_LT((a.rotation - b.rotation).cwiseAbs().maxCoeff(), kTolerance);
    EXPECT_LT((kdl.PalmJacobian(q) - dh.PalmJacobian(q)).cwiseAbs().maxCoeff(), kTolerance);
    const std::vector<Pose> la = kdl.BaseFromLinks(q), lb = dh.BaseFromLinks(q);
    ASSERT_EQ(la.size(), 7u);
    for (std::size_t i = 0; i < 7; ++i)
      EXPECT_LT((la[i].translation - lb[i].translation).norm(), kTolerance) << i;
    const Eigen::Vector3d p = lb[3] * Eigen::Vector3d(0.05, 0.02, -0.1);
    EXPECT_LT((kdl.PointJacobian(q, 3, p) - dh.PointJacobian(q, 3, p)).cwiseAbs().maxCoeff(),
              kTolerance);
  }
}

TEST(KdlArm, BadInputNamesTheFileAndTheReason) {
  try {
    KdlArm arm(kRobots / "no-such.urdf", "base", "flange");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no-such.urdf"), std::string::npos) << e.what();
  }
  try {
    KdlArm arm(kRobots / "kuka_lwr4.urdf", "base", "gripper");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("gripper"), std::string::npos) << e.what();
  }
}

TEST(MujocoModel, TheShippedMjcfIsTheLwr4) {
  char error[1000] = "";
  mjModel* m =
      mj_loadXML((kRobots / "kuka_lwr4.xml").string().c_str(), nullptr, error, sizeof(error));
  ASSERT_NE(m, nullptr) << error;
  mjData* d = mj_makeData(m);
  const SerialArm dh = KukaLwr4();
  ASSERT_EQ(m->nq, 7);
  const int site = mj_name2id(m, mjOBJ_SITE, "flange");
  ASSERT_GE(site, 0);
  std::mt19937 rng(22);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = RandomQ(dh, rng);
    for (int i = 0; i < 7; ++i) d->qpos[i] = q[i];
    mj_kinematics(m, d);
    const Pose b = dh.BaseFromPalm(q);
    Eigen::Vector3d p(d->site_xpos[3 * site], d->site_xpos[3 * site + 1],
                      d->site_xpos[3 * site + 2]);
    Eigen::Matrix3d r;
    for (int k = 0; k < 9; ++k) r(k / 3, k % 3) = d->site_xmat[9 * site + k];
    EXPECT_LT((p - b.translation).norm(), kTolerance);
    EXPECT_LT((r - b.rotation).cwiseAbs().maxCoeff(), kTolerance);
  }
  // Joint ranges as the DH model's.
  for (int i = 0; i < 7; ++i) {
    EXPECT_NEAR(m->jnt_range[2 * i], dh.limits().lower[i], kTolerance);
    EXPECT_NEAR(m->jnt_range[2 * i + 1], dh.limits().upper[i], kTolerance);
  }
  mj_deleteData(d);
  mj_deleteModel(m);
}

TEST(MujocoArm, TheSimulationsAdapterIsTheLwr4) {
  // The scene of the simulations (the tool inserted at the flange) through the MuJoCo adapter:
  // the same poses, link frames and Jacobians as the Eigen model (1e-8).
  sim::SceneSpec spec;
  spec.palm_from_tip.translation = Eigen::Vector3d(0, 0, 0.15);
  const sim::Scene scene(spec);
  const SerialArm dh = KukaLwr4();
  const sim::MujocoArm mj(scene.model(), dh.limits().velocity);
  ASSERT_EQ(mj.dof(), 7);
  EXPECT_LT((mj.limits().upper - dh.limits().upper).cwiseAbs().maxCoeff(), kTolerance);
  std::mt19937 rng(23);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = RandomQ(dh, rng);
    const Pose a = mj.BaseFromPalm(q), b = dh.BaseFromPalm(q);
    EXPECT_LT((a.translation - b.translation).norm(), kTolerance);
    EXPECT_LT((a.rotation - b.rotation).cwiseAbs().maxCoeff(), kTolerance);
    EXPECT_LT((mj.PalmJacobian(q) - dh.PalmJacobian(q)).cwiseAbs().maxCoeff(), kTolerance);
    const std::vector<Pose> la = mj.BaseFromLinks(q), lb = dh.BaseFromLinks(q);
    for (std::size_t i = 0; i < 7; ++i)
      EXPECT_LT((la[i].translation - lb[i].translation).norm(), kTolerance) << i;
  }
  EXPECT_THROW(sim::MujocoArm(scene.model(), Eigen::VectorXd::Ones(9)), std::invalid_argument);
}

}  // namespace
}  // namespace toolframe::control
