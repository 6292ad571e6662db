#include "toolframe/control/tactile_map.h"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"
#include "toolframe/core/json.h"

namespace toolframe::control {
namespace {

constexpr const char* kFormat = "toolframe.tactile-map/1";

nlohmann::json ToJson(const Eigen::VectorXd& v) {
  nlohmann::json j = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) j.push_back(v[i]);
  return j;
}

nlohmann::json ToJson(const Eigen::MatrixXd& m) {
  nlohmann::json j = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) j.push_back(ToJson(Eigen::VectorXd(m.row(r))));
  return j;
}

Eigen::VectorXd VectorFrom(const JsonView& v, std::optional<std::size_t> size = std::nullopt) {
  const std::vector<double> x = v.Numbers(size);
  return Eigen::Map<const Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(x.size()));
}

Eigen::MatrixXd MatrixFrom(const JsonView& v, std::size_t rows, std::size_t cols) {
  if (!v.IsArray() || v.Size() != rows)
    v.Fail("expected " + std::to_string(rows) + " rows of " + std::to_string(cols) + " numbers");
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  for (std::size_t r = 0; r < rows; ++r)
    m.row(static_cast<Eigen::Index>(r)) = VectorFrom(v.At(r), cols).transpose();
  return m;
}

}  // namespace

TactileMap LearnTactileMap(const Eigen::MatrixXd& readings, const Eigen::MatrixXd& actions,
                           const TactileMapOptions& options) {
  const Eigen::Index t = readings.rows(), n = readings.cols(), d = actions.cols();
  if (actions.rows() != t)
    throw std::invalid_argument("LearnTactileMap: " + std::to_string(t) + " readings but " +
                                std::to_string(actions.rows()) + " actions");
  if (n < 1 || d < 1) throw std::invalid_argument("LearnTactileMap: no sensors or no action");
  if (t < std::max(n, d) + 2)
    throw std::invalid_argument("LearnTactileMap: " + std::to_string(t) + " samples, at least " +
                                std::to_string(std::max(n, d) + 2) + " needed for " +
                                std::to_string(n) + " sensors");
  if (!readings.allFinite() || !actions.allFinite())
    throw std::invalid_argument("LearnTactileMap: a reading or an action is not finite");
  if (options.components < 1 || options.components > n)
    throw std::invalid_argument("LearnTactileMap: components must be in 1.." + std::to_string(n));
  const int k = options.components;

  TactileMap map;
  map.samples = static_cast<int>(t);
  map.sensor_mean = readings.colwise().mean().transpose();
  map.action_mean = actions.colwise().mean().transpose();
  const Eigen::MatrixXd s = readings.rowwise() - map.sensor_mean.transpose();
  const Eigen::MatrixXd a = actions.rowwise() - map.action_mean.transpose();
  // Eq. (7) (divided by T - 1, which changes no eigenvector).
  const Eigen::MatrixXd cov = s.transpose() * s / static_cast<double>(t - 1);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  map.eigenvalues = eig.eigenvalues().reverse();
  map.projection.resize(k, n);
  for (int i = 0; i < k; ++i) {
    Eigen::VectorXd v = eig.eigenvectors().col(n - 1 - i);
    // A sign convention, so that a relearned map is comparable: the largest component positive.
    Eigen::Index big;
    v.cwiseAbs().maxCoeff(&big);
    if (v[big] < 0) v = -v;
    map.projection.row(i) = v.transpose();
  }
  // Eq. (8) on the exploration, then eq. (9) by ordinary least squares: x = J (a - a bar).
  const Eigen::MatrixXd x = s * map.projection.transpose();  // T x k
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const double top = svd.singularValues()(0);
  // Rounding leaves ~1e-16 of the actions' magnitude in a centred constant column: "varies"
  // means singular values above 1e-9 of that magnitude (times sqrt(T), the column norm's scale).
  const double scale =
      std::max(actions.cwiseAbs().maxCoeff(), 1e-300) * std::sqrt(static_cast<double>(t));
  if (!(top > 1e-9 * scale) || svd.singularValues()(d - 1) < 1e-9 * top)
    throw std::invalid_argument(
        "LearnTactileMap: the actions do not vary in every dimension (the Jacobian cannot be "
        "identified): explore along each action component");
  map.jacobian = svd.solve(x).transpose();  // (d x k)^T
  map.jacobian_pinv = map.jacobian.completeOrthogonalDecomposition().pseudoInverse();
  map.target_state = x.colwise().mean().transpose();
  map.fit_r2 = 1.0;
  const Eigen::MatrixXd residual = x - a * map.jacobian.transpose();
  for (int i = 0; i < k; ++i) {
    const double total = x.col(i).squaredNorm();
    const double r2 = total > 0 ? 1.0 - residual.col(i).squaredNorm() / total : 0.0;
    map.fit_r2 = std::min(map.fit_r2, r2);
  }
  double worst = 0;
  for (Eigen::Index r = 0; r < t; ++r)
    worst = std::max(worst, OffSubspaceResidual(map, readings.row(r).transpose()));
  map.slip_threshold = options.slip_factor * worst;
  return map;
}

Eigen::VectorXd TactileState(const TactileMap& map, const Eigen::VectorXd& reading) {
  if (reading.size() != map.sensor_mean.size())
    throw std::invalid_argument("TactileState: " + std::to_string(reading.size()) +
                                " readings for a map of " + std::to_string(map.sensor_mean.size()) +
                                " sensors");
  return map.projection * (reading - map.sensor_mean);
}

Eigen::VectorXd NextAction(const TactileMap& map, const Eigen::VectorXd& action,
                           const Eigen::VectorXd& reading, double gain) {
  const Eigen::VectorXd x = TactileState(map, reading);
  if (map.jacobian_pinv.rows() != action.size())
    throw std::invalid_argument("NextAction: " + std::to_string(action.size()) +
                                " action components for a map of " +
                                std::to_string(map.jacobian_pinv.rows()));
  return action + gain * map.jacobian_pinv * (map.target_state - x);
}

double OffSubspaceResidual(const TactileMap& map, const Eigen::VectorXd& reading) {
  const Eigen::VectorXd s = reading - map.sensor_mean;
  return (s - map.projection.transpose() * (map.projection * s)).norm();
}

void WriteTactileMap(const TactileMap& map, const std::filesystem::path& path) {
  nlohmann::ordered_json j;
  j["format"] = kFormat;
  j["sensors"] = map.sensor_mean.size();
  j["actions"] = map.action_mean.size();
  j["components"] = map.projection.rows();
  j["samples"] = map.samples;
  j["sensor_mean"] = ToJson(map.sensor_mean);
  j["projection"] = ToJson(map.projection);
  j["eigenvalues"] = ToJson(map.eigenvalues);
  j["action_mean"] = ToJson(map.action_mean);
  j["jacobian"] = ToJson(map.jacobian);
  j["target_state"] = ToJson(map.target_state);
  j["fit_r2"] = map.fit_r2;
  j["slip_threshold"] = map.slip_threshold;
  WriteFileAtomic(path, j.dump(2) + "\n");
}

TactileMap ReadTactileMap(const std::filesystem::path& path) {
  const nlohmann::json doc = ReadJsonFile(path);
  const JsonView root(doc, path.string());
  if (!root.IsObject()) root.Fail("expected an object");
  if (root.At("format").String() != kFormat)
    root.At("format").Fail(std::string("unsupported format (expected \"") + kFormat + "\")");
  const auto count = [&](const char* key) {
    const std::int64_t v = root.At(key).Integer();
    if (v < 1 || v > 100000) root.At(key).Fail("must be in 1..100000");
    return static_cast<std::size_t>(v);
  };
  const std::size_t n = count("sensors"), d = count("actions"), k = count("components");
  if (k > n) root.At("components").Fail("more components than sensors");
  TactileMap map;
  map.samples = static_cast<int>(root.At("samples").Integer());
  map.sensor_mean = VectorFrom(root.At("sensor_mean"), n);
  map.projection = MatrixFrom(root.At("projection"), k, n);
  map.eigenvalues = VectorFrom(root.At("eigenvalues"), n);
  map.action_mean = VectorFrom(root.At("action_mean"), d);
  map.jacobian = MatrixFrom(root.At("jacobian"), k, d);
  map.jacobian_pinv = map.jacobian.completeOrthogonalDecomposition().pseudoInverse();
  map.target_state = VectorFrom(root.At("target_state"), k);
  map.fit_r2 = root.At("fit_r2").Number();
  map.slip_threshold = root.At("slip_threshold").Number();
  if (map.slip_threshold < 0) root.At("slip_threshold").Fail("must be >= 0");
  // The projection's rows are orthonormal in a map this library wrote; anything else would make
  // OffSubspaceResidual meaningless.
  const Eigen::MatrixXd gram = map.projection * map.projection.transpose();
  const double off =
      (gram - Eigen::MatrixXd::Identity(gram.rows(), gram.cols())).cwiseAbs().maxCoeff();
  if (off > 1e-6)
    root.At("projection")
        .Fail("rows are not orthonormal (max |P P^T - I| = " + std::to_string(off) + ")");
  return map;
}

}  // namespace toolframe::control
