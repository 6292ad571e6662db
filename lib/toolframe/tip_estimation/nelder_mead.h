// A textbook Nelder-Mead simplex minimiser (Nelder & Mead 1965, in the form of Lagarias et al. 1998
// and of SciPy's `minimize(method="Nelder-Mead")`): reflection 1, expansion 2, contraction 1/2,
// shrink 1/2, greedy minimisation on expansion. Derivative-free; the reference the Ceres solve of
// the tip estimator is checked against (docs/tip-estimation.md). Eigen only.
#pragma once

#include <Eigen/Core>
#include <functional>

namespace toolframe::tip_estimation {

struct NelderMeadOptions {
  // The initial simplex: the start and the start plus initial_step along each coordinate axis.
  double initial_step = 0.01;
  // Converged when both hold (SciPy's xatol / fatol test): every vertex within x_tolerance of the
  // best in every coordinate, and every vertex's value within f_tolerance of the best's.
  double x_tolerance = 1e-10;
  double f_tolerance = 1e-10;
  int max_evaluations = 20000;
};

struct NelderMeadResult {
  Eigen::VectorXd x;  // the best vertex
  double value = 0.0;
  int iterations = 0;
  int evaluations = 0;
  bool converged = false;  // false: max_evaluations reached first
};

// Minimises f from `start`. A NaN value counts as +infinity (the vertex is never kept as best).
NelderMeadResult MinimizeNelderMead(const std::function<double(const Eigen::VectorXd&)>& f,
                                    const Eigen::VectorXd& start,
                                    const NelderMeadOptions& options = {});

}  // namespace toolframe::tip_estimation
