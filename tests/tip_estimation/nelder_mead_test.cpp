// The Nelder-Mead reference minimiser on textbook functions.
#include "toolframe/tip_estimation/nelder_mead.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace toolframe::tip_estimation {
namespace {

TEST(NelderMead, Rosenbrock) {
  const auto rosenbrock = [](const Eigen::VectorXd& x) {
    return 100.0 * std::pow(x(1) - x(0) * x(0), 2) + std::pow(1.0 - x(0), 2);
  };
  NelderMeadOptions options;
  options.initial_step = 0.5;
  const NelderMeadResult r = MinimizeNelderMead(rosenbrock, Eigen::Vector2d(-1.2, 1.0), options);
  EXPECT_TRUE(r.converged);
  // 1e-6: with f within 1e-10 of the minimum, the narrow valley allows |x - 1| ~ sqrt(1e-10 / 1)
  // along it, so 1e-4 would be guaranteed; the simplex's x tolerance (1e-10) makes it far closer.
  EXPECT_LT((r.x - Eigen::Vector2d(1.0, 1.0)).norm(), 1e-6);
  EXPECT_LT(r.value, 1e-12);
  EXPECT_GT(r.iterations, 50);  // it did work: the published count from (-1.2, 1) is ~ 100-200
}

TEST(NelderMead, AnisotropicQuadraticIn3D) {
  const Eigen::Vector3d centre(0.1, -0.2, 0.3);
  const auto f = [&](const Eigen::VectorXd& x) {
    const Eigen::Vector3d d = Eigen::Vector3d(x) - centre;
    return 1e6 * d(0) * d(0) + 1e4 * d(1) * d(1) + 1e2 * d(2) * d(2) + 7.0;
  };
  const NelderMeadResult r = MinimizeNelderMead(f, Eigen::Vector3d::Zero());
  EXPECT_TRUE(r.converged);
  // The weakest direction (1e2) with f within 1e-10: |d| <= sqrt(1e-10 / 1e2) = 1e-6.
  EXPECT_LT((Eigen::Vector3d(r.x) - centre).norm(), 1e-6);
  EXPECT_NEAR(r.value, 7.0, 1e-10);
}

TEST(NelderMead, NanCountsAsInfinityAndTheBudgetStopsIt) {
  const auto f = [](const Eigen::VectorXd& x) {
    return x(0) < 0 ? std::numeric_limits<double>::quiet_NaN() : (x(0) - 1) * (x(0) - 1);
  };
  const NelderMeadResult r = MinimizeNelderMead(f, Eigen::VectorXd::Constant(1, 0.5));
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.x(0), 1.0, 1e-5);

  NelderMeadOptions budget;
  budget.max_evaluations = 10;
  const auto sphere = [](const Eigen::VectorXd& x) { return x.squaredNorm(); };
  const NelderMeadResult b = MinimizeNelderMead(sphere, Eigen::VectorXd::Constant(4, 1.0), budget);
  EXPECT_FALSE(b.converged);
  EXPECT_LE(b.evaluations, 10 + 4);  // one iteration may finish (a shrink evaluates n more)
}

}  // namespace
}  // namespace toolframe::tip_estimation
