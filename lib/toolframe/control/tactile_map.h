// Learned tool-in-hand control from touch (paper 1 sec. 2.2 and 5, eqs. 7-10): PCA of the raw
// tactile readings recorded while probing, ordinary least squares from the action to the tactile
// state, and the closed loop a(t+1) = a(t) + J^+ (x* - x). Slip (or a changed grasp) shows as
// readings off the principal subspace. Eigen and nlohmann-json only: the runtime loads the file
// `toolframe tactile learn` writes (docs/tactile.md).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>

namespace toolframe::control {

struct TactileMapOptions {
  int components = 1;  // principal components kept (the task's constrained dimensions)
  // Slip threshold: this many times the largest off-subspace residual seen while exploring.
  double slip_factor = 3.0;
};

struct TactileMap {
  Eigen::VectorXd sensor_mean;    // s bar, n
  Eigen::MatrixXd projection;     // P, k x n: the leading eigenvectors of eq. (7)'s covariance
  Eigen::VectorXd eigenvalues;    // all n, descending (the covariance's, divided by T - 1)
  Eigen::VectorXd action_mean;    // a bar, d
  Eigen::MatrixXd jacobian;       // J, k x d: eq. (9)'s regression coefficients
  Eigen::MatrixXd jacobian_pinv;  // J^+, d x k (computed by Learn and Read, not stored)
  Eigen::VectorXd target_state;   // x*, k: the mean state while exploring (0 by construction)
  double fit_r2 = 0;              // of eq. (9) over the exploration, worst component
  double slip_threshold = 0;      // residual off the subspace above which Slipping() is true
  int samples = 0;
};

// Learns from T samples: readings T x n, actions T x d. Throws std::invalid_argument when there
// are fewer samples than n + 2 or d + 2, a non-finite value, components outside 1..min(n, d... ),
// or actions that never vary (J cannot be identified).
TactileMap LearnTactileMap(const Eigen::MatrixXd& readings, const Eigen::MatrixXd& actions,
                           const TactileMapOptions& options = {});

// Eq. (8): x = P (s - s bar).
Eigen::VectorXd TactileState(const TactileMap& map, const Eigen::VectorXd& reading);
// Eq. (10): a + J^+ (x* - x), with `gain` (1: the paper's) scaling the correction.
Eigen::VectorXd NextAction(const TactileMap& map, const Eigen::VectorXd& action,
                           const Eigen::VectorXd& reading, double gain = 1.0);
// |(s - s bar) - P^T P (s - s bar)|: the part of a reading the learned subspace does not explain.
double OffSubspaceResidual(const TactileMap& map, const Eigen::VectorXd& reading);
inline bool Slipping(const TactileMap& map, const Eigen::VectorXd& reading) {
  return OffSubspaceResidual(map, reading) > map.slip_threshold;
}

// The file (format toolframe.tactile-map/1, JSON), written atomically; Read throws InputError
// naming the file, the field and the reason.
void WriteTactileMap(const TactileMap& map, const std::filesystem::path& path);
TactileMap ReadTactileMap(const std::filesystem::path& path);

}  // namespace toolframe::control
