#include "toolframe/camera/pinhole.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace toolframe::camera {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The 14 coefficients, zero-padded, in OpenCV's order.
struct Coefficients {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0, k4 = 0, k5 = 0, k6 = 0;
  double s1 = 0, s2 = 0, s3 = 0, s4 = 0, tau_x = 0, tau_y = 0;
};

Coefficients Pad(const std::vector<double>& d) {
  std::array<double, 14> k{};
  std::copy_n(d.begin(), std::min<std::size_t>(d.size(), 14), k.begin());
  return {k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7], k[8], k[9], k[10], k[11], k[12], k[13]};
}

bool HasTilt(const Coefficients& k) { return k.tau_x != 0.0 || k.tau_y != 0.0; }

// Radial, tangential and thin-prism distortion of normalised coordinates (before the tilt), with
// the operation order of cv::projectPoints so results agree to the last bits.
Eigen::Vector2d Distort(const Coefficients& k, double x, double y) {
  const double r2 = x * x + y * y;
  const double r4 = r2 * r2;
  const double r6 = r4 * r2;
  const double a1 = 2 * x * y;
  const double a2 = r2 + 2 * x * x;
  const double a3 = r2 + 2 * y * y;
  const double cdist = 1 + k.k1 * r2 + k.k2 * r4 + k.k3 * r6;
  const double icdist2 = 1. / (1 + k.k4 * r2 + k.k5 * r4 + k.k6 * r6);
  return {x * cdist * icdist2 + k.p1 * a1 + k.p2 * a2 + k.s1 * r2 + k.s2 * r4,
          y * cdist * icdist2 + k.p1 * a3 + k.p2 * a1 + k.s3 * r2 + k.s4 * r4};
}

// Distort and its Jacobian d(distorted)/d(x, y).
Eigen::Vector2d DistortWithJacobian(const Coefficients& k, const Eigen::Vector2d& p,
                                    Eigen::Matrix2d* jacobian) {
  const double x = p.x(), y = p.y();
  const double r2 = x * x + y * y;
  const double num = 1 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
  const double den = 1 + r2 * (k.k4 + r2 * (k.k5 + r2 * k.k6));
  const double dnum = k.k1 + r2 * (2 * k.k2 + 3 * r2 * k.k3);  // d num / d r2
  const double dden = k.k4 + r2 * (2 * k.k5 + 3 * r2 * k.k6);
  const double radial = num / den;
  const double dradial = (dnum * den - num * dden) / (den * den);  // d radial / d r2
  const double dprism = 2 * r2;                                    // d r4 / d r2
  // d r2/dx = 2x, d r2/dy = 2y.
  (*jacobian)(0, 0) =
      radial + x * dradial * 2 * x + 2 * k.p1 * y + 6 * k.p2 * x + (k.s1 + k.s2 * dprism) * 2 * x;
  (*jacobian)(0, 1) =
      x * dradial * 2 * y + 2 * k.p1 * x + 2 * k.p2 * y + (k.s1 + k.s2 * dprism) * 2 * y;
  (*jacobian)(1, 0) =
      y * dradial * 2 * x + 2 * k.p1 * x + 2 * k.p2 * y + (k.s3 + k.s4 * dprism) * 2 * x;
  (*jacobian)(1, 1) =
      radial + y * dradial * 2 * y + 6 * k.p1 * y + 2 * k.p2 * x + (k.s3 + k.s4 * dprism) * 2 * y;
  return {x * radial + 2 * k.p1 * x * y + k.p2 * (r2 + 2 * x * x) + k.s1 * r2 + k.s2 * r2 * r2,
          y * radial + k.p1 * (r2 + 2 * y * y) + 2 * k.p2 * x * y + k.s3 * r2 + k.s4 * r2 * r2};
}

const char* CoefficientName(std::size_t i) {
  static constexpr std::array<const char*, 14> kOrder = {
      "k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6", "s1", "s2", "s3", "s4", "tau_x", "tau_y"};
  return i < kOrder.size() ? kOrder[i] : "?";
}

std::string Num(double v) {
  std::ostringstream out;
  out.precision(10);
  out << v;
  return out.str();
}

}  // namespace

Eigen::Matrix3d TiltMatrix(double tau_x, double tau_y) {
  const double c_x = std::cos(tau_x), s_x = std::sin(tau_x);
  const double c_y = std::cos(tau_y), s_y = std::sin(tau_y);
  Eigen::Matrix3d rot_x;
  rot_x << 1, 0, 0, 0, c_x, s_x, 0, -s_x, c_x;
  Eigen::Matrix3d rot_y;
  rot_y << c_y, 0, -s_y, 0, 1, 0, s_y, 0, c_y;
  const Eigen::Matrix3d rot_xy = rot_y * rot_x;
  Eigen::Matrix3d proj_z;
  proj_z << rot_xy(2, 2), 0, -rot_xy(0, 2), 0, rot_xy(2, 2), -rot_xy(1, 2), 0, 0, 1;
  return proj_z * rot_xy;
}

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d k;
  k << fx_px, 0, cx_px, 0, fy_px, cy_px, 0, 0, 1;
  return k;
}

bool PinholeCamera::IsDistortionFree() const {
  return std::all_of(distortion.begin(), distortion.end(), [](double d) { return d == 0.0; });
}

Eigen::Vector2d PinholeCamera::Project(const Eigen::Vector3d& x_in_camera) const {
  if (!(x_in_camera.z() > 0)) return {kNaN, kNaN};
  const double inv_z = 1. / x_in_camera.z();
  const double x = x_in_camera.x() * inv_z;
  const double y = x_in_camera.y() * inv_z;
  const Coefficients k = Pad(distortion);
  Eigen::Vector2d d = Distort(k, x, y);
  if (HasTilt(k)) {
    const Eigen::Vector3d tilted = TiltMatrix(k.tau_x, k.tau_y) * Eigen::Vector3d(d.x(), d.y(), 1);
    const double inv_proj = tilted.z() != 0.0 ? 1. / tilted.z() : 1.;
    d = {inv_proj * tilted.x(), inv_proj * tilted.y()};
  }
  return {d.x() * fx_px + cx_px, d.y() * fy_px + cy_px};
}

std::optional<Eigen::Vector2d> PinholeCamera::NormalizedFromPixel(const Eigen::Vector2d& px) const {
  Eigen::Vector2d target((px.x() - cx_px) / fx_px, (px.y() - cy_px) / fy_px);
  const Coefficients k = Pad(distortion);
  if (HasTilt(k)) {
    const Eigen::Vector3d untilted =
        TiltMatrix(k.tau_x, k.tau_y).inverse() * Eigen::Vector3d(target.x(), target.y(), 1);
    target = untilted.head<2>() / untilted.z();
  }
  if (!target.allFinite()) return std::nullopt;
  if (IsDistortionFree()) return target;

  const double scale = 1.0 + target.norm();
  Eigen::Vector2d p = target;  // OpenCV's starting point as well
  Eigen::Matrix2d jacobian;
  Eigen::Vector2d residual = DistortWithJacobian(k, p, &jacobian) - target;
  for (int iteration = 0; iteration < 50; ++iteration) {
    const double norm = residual.norm();
    if (!(norm > 1e-15 * scale)) break;  // converged to rounding (or NaN: caught below)
    const double det = jacobian.determinant();
    if (!(std::abs(det) > 1e-12)) return std::nullopt;
    const Eigen::Vector2d step = jacobian.inverse() * residual;
    // Backtracking: accept the first step length that lowers the residual.
    bool improved = false;
    double length = 1.0;
    for (int halving = 0; halving < 40; ++halving, length *= 0.5) {
      const Eigen::Vector2d q = p - length * step;
      Eigen::Matrix2d q_jacobian;
      const Eigen::Vector2d q_residual = DistortWithJacobian(k, q, &q_jacobian) - target;
      if (q_residual.norm() < norm) {
        p = q;
        residual = q_residual;
        jacobian = q_jacobian;
        improved = true;
        break;
      }
    }
    if (!improved) break;  // at the rounding floor
  }
  if (!(residual.norm() <= 1e-12 * scale) || !p.allFinite()) return std::nullopt;
  // On the unfolded branch the radial factor is positive and the map locally orientation
  // preserving; beyond the fold (or on the far branch where both change sign) it is not.
  const double r2 = p.squaredNorm();
  const double radial =
      (1 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3))) / (1 + r2 * (k.k4 + r2 * (k.k5 + r2 * k.k6)));
  if (!(radial > 0) || !(jacobian.determinant() > 0)) return std::nullopt;
  return p;
}

std::optional<Eigen::Vector2d> PinholeCamera::UndistortPixel(const Eigen::Vector2d& px) const {
  const std::optional<Eigen::Vector2d> n = NormalizedFromPixel(px);
  if (!n) return std::nullopt;
  return Eigen::Vector2d(n->x() * fx_px + cx_px, n->y() * fy_px + cy_px);
}

Eigen::Vector3d PinholeCamera::Unproject(const Eigen::Vector2d& px, double depth_m) const {
  if (!IsDistortionFree()) {
    throw std::logic_error(
        "PinholeCamera::Unproject needs a distortion-free camera; use NormalizedFromPixel");
  }
  return {(px.x() - cx_px) / fx_px * depth_m, (px.y() - cy_px) / fy_px * depth_m, depth_m};
}

std::optional<std::string> PinholeCamera::Check() const {
  const std::optional<CameraProblem> problem = FindCameraProblem(*this);
  if (!problem) return std::nullopt;
  return problem->reason;
}

std::optional<CameraProblem> FindCameraProblem(const PinholeCamera& camera) {
  auto side = [](const char* name, int value) -> std::optional<std::string> {
    if (value >= 1 && value <= kMaxImageSidePx) return std::nullopt;
    return std::string("image ") + name + " " + std::to_string(value) + " px is not in [1, " +
           std::to_string(kMaxImageSidePx) + "]";
  };
  if (auto reason = side("width", camera.width_px))
    return CameraProblem{CameraField::kWidth, *reason};
  if (auto reason = side("height", camera.height_px)) {
    return CameraProblem{CameraField::kHeight, *reason};
  }
  auto focal = [](const char* name, double f) -> std::optional<std::string> {
    if (std::isfinite(f) && f > 0) return std::nullopt;
    return std::string("focal length ") + name + " = " + Num(f) + " px must be finite and > 0";
  };
  if (auto reason = focal("fx", camera.fx_px)) {
    return CameraProblem{CameraField::kIntrinsics, *reason};
  }
  if (auto reason = focal("fy", camera.fy_px)) {
    return CameraProblem{CameraField::kIntrinsics, *reason};
  }
  auto centre = [](const char* name, double c, int size) -> std::optional<std::string> {
    if (std::isfinite(c) && c >= -size && c <= 2.0 * size) return std::nullopt;
    return std::string("principal point ") + name + " = " + Num(c) + " px is outside [" +
           std::to_string(-size) + ", " + std::to_string(2 * size) +
           "] (the image extended by its size on each side)";
  };
  if (auto reason = centre("cx", camera.cx_px, camera.width_px)) {
    return CameraProblem{CameraField::kIntrinsics, *reason};
  }
  if (auto reason = centre("cy", camera.cy_px, camera.height_px)) {
    return CameraProblem{CameraField::kIntrinsics, *reason};
  }
  const std::size_t n = camera.distortion.size();
  if (std::find(kDistortionSizes.begin(), kDistortionSizes.end(), n) == kDistortionSizes.end()) {
    return CameraProblem{CameraField::kDistortion,
                         std::to_string(n) +
                             " distortion coefficients; OpenCV's model takes 0, 4, 5, 8, 12 or "
                             "14 (k1,k2,p1,p2[,k3[,k4,k5,k6[,s1,s2,s3,s4[,tau_x,tau_y]]]])"};
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(camera.distortion[i])) {
      return CameraProblem{CameraField::kDistortion, std::string("distortion coefficient ") +
                                                         CoefficientName(i) + " is not finite"};
    }
  }
  return std::nullopt;
}

}  // namespace toolframe::camera
