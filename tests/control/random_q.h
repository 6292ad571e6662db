// A configuration drawn uniformly within an arm's joint ranges (the control tests' shared helper).
#pragma once

#include <Eigen/Core>
#include <random>

#include "toolframe/control/arm.h"

namespace toolframe::control::testing {

inline Eigen::VectorXd RandomQ(const ArmModel& arm, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::VectorXd q(arm.dof());
  for (int i = 0; i < arm.dof(); ++i)
    q[i] = arm.limits().lower[i] + u(rng) * (arm.limits().upper[i] - arm.limits().lower[i]);
  return q;
}

}  // namespace toolframe::control::testing
