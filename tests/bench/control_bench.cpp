// One control step of the runtime on the 7-DOF KUKA LWR 4+ (issue 8's speed target: <= 20 us
// with three priority levels): the tool-augmented kinematics, a tip-position task, an axis
// alignment task and the joint-limit gradient, solved by the strict hierarchy.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>

#include "toolframe/control/arm.h"
#include "toolframe/control/prioritized.h"
#include "toolframe/control/tasks.h"
#include "toolframe/control/tool_chain.h"

namespace {

using namespace toolframe::control;

Pose Tip() {
  Pose t;
  t.rotation = Eigen::AngleAxisd(0.45, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  t.translation = Eigen::Vector3d(0.03, -0.02, 0.18);
  return t;
}

Eigen::VectorXd Q() {
  Eigen::VectorXd q(7);
  q << 0.3, 0.6, -0.2, -1.2, 0.4, 0.8, 0.1;
  return q;
}

void BM_ControlStep3Levels(benchmark::State& state) {
  const SerialArm arm = KukaLwr4();
  const ToolChain chain(arm, Tip());
  const Eigen::VectorXd q = Q();
  const Eigen::Vector3d target = chain.BaseFromTip(q).translation + Eigen::Vector3d(0.05, 0, -0.02);
  for (auto _ : state) {
    std::vector<Task> tasks;
    tasks.push_back(TipPositionTask(chain, q, target, 2.0, 0.2));
    tasks.push_back(
        AxisAlignmentTask(chain, q, Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0, 0, -1), 1.0));
    tasks.push_back(Task{"joint limits", Eigen::MatrixXd::Identity(7, 7),
                         -0.5 * JointLimitGradient(q, arm.limits(), 2)});
    PrioritizedResult r = SolvePrioritized(tasks, 7);
    ClampJointVelocity(&r.q_dot, arm.limits().velocity);
    benchmark::DoNotOptimize(r.q_dot.data());
  }
}
BENCHMARK(BM_ControlStep3Levels)->Unit(benchmark::kMicrosecond);

void BM_TipJacobian(benchmark::State& state) {
  const SerialArm arm = KukaLwr4();
  const ToolChain chain(arm, Tip());
  const Eigen::VectorXd q = Q();
  for (auto _ : state) {
    Jacobian j = chain.TipJacobian(q);
    benchmark::DoNotOptimize(j.data());
  }
}
BENCHMARK(BM_TipJacobian)->Unit(benchmark::kMicrosecond);

void BM_DampedPseudoInverse3x7(benchmark::State& state) {
  const SerialArm arm = KukaLwr4();
  const ToolChain chain(arm, Tip());
  const Eigen::MatrixXd j = chain.TipPositionJacobian(Q());
  for (auto _ : state) {
    Eigen::MatrixXd p = DampedPseudoInverse(j);
    benchmark::DoNotOptimize(p.data());
  }
}
BENCHMARK(BM_DampedPseudoInverse3x7)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
