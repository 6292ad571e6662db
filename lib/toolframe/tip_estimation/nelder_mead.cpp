#include "toolframe/tip_estimation/nelder_mead.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

namespace toolframe::tip_estimation {

NelderMeadResult MinimizeNelderMead(const std::function<double(const Eigen::VectorXd&)>& f,
                                    const Eigen::VectorXd& start,
                                    const NelderMeadOptions& options) {
  constexpr double kReflection = 1.0, kExpansion = 2.0, kContraction = 0.5, kShrink = 0.5;
  const int n = static_cast<int>(start.size());
  NelderMeadResult result;
  auto evaluate = [&](const Eigen::VectorXd& x) {
    ++result.evaluations;
    const double value = f(x);
    return std::isnan(value) ? std::numeric_limits<double>::infinity() : value;
  };

  std::vector<Eigen::VectorXd> vertex(n + 1, start);
  std::vector<double> value(n + 1);
  for (int j = 0; j < n; ++j) vertex[j + 1](j) += options.initial_step;
  for (int j = 0; j <= n; ++j) value[j] = evaluate(vertex[j]);

  std::vector<int> order(n + 1);
  auto sort_vertices = [&] {
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return value[a] < value[b]; });
    std::vector<Eigen::VectorXd> v(n + 1);
    std::vector<double> fv(n + 1);
    for (int j = 0; j <= n; ++j) {
      v[j] = vertex[order[j]];
      fv[j] = value[order[j]];
    }
    vertex.swap(v);
    value.swap(fv);
  };
  sort_vertices();

  while (true) {
    // Converged? (best is vertex 0)
    double x_spread = 0.0, f_spread = 0.0;
    for (int j = 1; j <= n; ++j) {
      x_spread = std::max(x_spread, (vertex[j] - vertex[0]).cwiseAbs().maxCoeff());
      f_spread = std::max(f_spread, std::abs(value[j] - value[0]));
    }
    if (x_spread <= options.x_tolerance && f_spread <= options.f_tolerance) {
      result.converged = true;
      break;
    }
    if (result.evaluations >= options.max_evaluations) break;
    ++result.iterations;

    Eigen::VectorXd centroid = Eigen::VectorXd::Zero(n);
    for (int j = 0; j < n; ++j) centroid += vertex[j];
    centroid /= n;
    const Eigen::VectorXd& worst = vertex[n];

    const Eigen::VectorXd reflected = centroid + kReflection * (centroid - worst);
    const double f_reflected = evaluate(reflected);
    bool shrink = false;
    if (f_reflected < value[0]) {
      const Eigen::VectorXd expanded = centroid + kExpansion * (reflected - centroid);
      const double f_expanded = evaluate(expanded);
      if (f_expanded < f_reflected) {
        vertex[n] = expanded;
        value[n] = f_expanded;
      } else {
        vertex[n] = reflected;
        value[n] = f_reflected;
      }
    } else if (f_reflected < value[n - 1]) {
      vertex[n] = reflected;
      value[n] = f_reflected;
    } else if (f_reflected < value[n]) {  // outside contraction
      const Eigen::VectorXd contracted = centroid + kContraction * (reflected - centroid);
      const double f_contracted = evaluate(contracted);
      if (f_contracted <= f_reflected) {
        vertex[n] = contracted;
        value[n] = f_contracted;
      } else {
        shrink = true;
      }
    } else {  // inside contraction
      const Eigen::VectorXd contracted = centroid + kContraction * (worst - centroid);
      const double f_contracted = evaluate(contracted);
      if (f_contracted < value[n]) {
        vertex[n] = contracted;
        value[n] = f_contracted;
      } else {
        shrink = true;
      }
    }
    if (shrink) {
      for (int j = 1; j <= n; ++j) {
        vertex[j] = vertex[0] + kShrink * (vertex[j] - vertex[0]);
        value[j] = evaluate(vertex[j]);
      }
    }
    sort_vertices();
  }
  result.x = vertex[0];
  result.value = value[0];
  return result;
}

}  // namespace toolframe::tip_estimation
