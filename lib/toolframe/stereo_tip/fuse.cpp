#include "toolframe/stereo_tip/fuse.h"

#include <algorithm>
#include <cmath>

#include "toolframe/core/numbers.h"

namespace toolframe::stereo_tip {

std::optional<FusedTip> FuseViews(const std::vector<Rigid3>& views, const FuseOptions& options) {
  if (views.empty()) return std::nullopt;
  const std::size_t n = views.size();
  FusedTip out;
  out.inlier.assign(n, true);
  std::vector<Eigen::Vector3d> p(n), z(n), x(n);
  for (std::size_t i = 0; i < n; ++i) {
    p[i] = views[i].translation;
    const Eigen::Matrix3d r = views[i].RotationMatrix();
    x[i] = r.col(0);
    z[i] = r.col(2);
  }
  if (n >= 3) {
    Eigen::Vector3d median;
    for (int k = 0; k < 3; ++k) {
      std::vector<double> c;
      c.reserve(n);
      for (const Eigen::Vector3d& q : p) c.push_back(q(k));
      median(k) = UpperMedian(c);
    }
    std::vector<double> r;
    r.reserve(n);
    for (const Eigen::Vector3d& q : p) r.push_back((q - median).norm());
    const double limit = std::max(options.min_position_threshold_m, 3.0 * 1.4826 * UpperMedian(r));
    for (std::size_t i = 0; i < n; ++i) out.inlier[i] = r[i] <= limit;
    Eigen::Vector3d mean_z = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < n; ++i)
      if (out.inlier[i]) mean_z += z[i];
    mean_z.normalize();
    std::vector<double> a;
    for (std::size_t i = 0; i < n; ++i)
      if (out.inlier[i]) a.push_back(AngleBetween(z[i], mean_z));
    const double axis_limit =
        std::max(options.min_axis_threshold_rad, 3.0 * 1.4826 * UpperMedian(a));
    for (std::size_t i = 0; i < n; ++i)
      out.inlier[i] = out.inlier[i] && AngleBetween(z[i], mean_z) <= axis_limit;
  }
  Eigen::Vector3d mean_p = Eigen::Vector3d::Zero(), mean_z = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    if (!out.inlier[i]) continue;
    mean_p += p[i];
    mean_z += z[i];
    ++out.used;
  }
  out.rejected = static_cast<int>(n) - out.used;
  mean_p /= out.used;
  mean_z.normalize();
  Eigen::Vector3d mean_x = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i)
    if (out.inlier[i]) mean_x += x[i] - x[i].dot(mean_z) * mean_z;
  if (mean_x.norm() < 1e-6) mean_x = mean_z.unitOrthogonal();
  mean_x.normalize();
  Eigen::Matrix3d r;
  r.col(0) = mean_x;
  r.col(1) = mean_z.cross(mean_x);
  r.col(2) = mean_z;
  out.hand_from_tip = Rigid3(r, mean_p);
  double sp = 0.0, sa = 0.0;
  Eigen::Matrix3d cov_p = Eigen::Matrix3d::Zero();
  Eigen::Matrix2d cov_r = Eigen::Matrix2d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    if (!out.inlier[i]) continue;
    const Eigen::Vector3d dp = p[i] - mean_p;
    sp += dp.squaredNorm();
    cov_p += dp * dp.transpose();
    sa += std::pow(AngleBetween(z[i], mean_z), 2);
    // The axis's small rotation in the fused tip frame: z_i ~ z + ry x - rx y.
    const Eigen::Vector2d rxy(-z[i].dot(r.col(1)), z[i].dot(r.col(0)));
    cov_r += rxy * rxy.transpose();
  }
  out.position_rms_m = std::sqrt(sp / out.used);
  out.axis_rms_rad = std::sqrt(sa / out.used);
  if (out.used >= 2) {
    // Covariance of the mean: the sample covariance over n.
    const double k = 1.0 / (static_cast<double>(out.used - 1) * out.used);
    Eigen::Matrix<double, 6, 6> c = Eigen::Matrix<double, 6, 6>::Zero();
    c.block<3, 3>(0, 0) = cov_p * k;
    c.block<2, 2>(3, 3) = cov_r * k;
    c(5, 5) = M_PI * M_PI / 3.0;
    out.covariance = c;
  }
  return out;
}

}  // namespace toolframe::stereo_tip
