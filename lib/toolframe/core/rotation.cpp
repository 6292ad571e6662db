#include "toolframe/core/rotation.h"

#include <Eigen/SVD>
#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>

namespace toolframe {
namespace {

constexpr double kPi = std::numbers::pi;

// atan2 returns [-pi, pi]; the documented range of the outer Euler angles is (-pi, pi].
double WrapToHalfOpenPi(double angle_rad) { return angle_rad <= -kPi ? kPi : angle_rad; }

// Below this rotation angle MatrixFromRotationVector uses the Taylor series of sin(t)/t and
// (1 - cos(t))/t^2; the first omitted terms (t^4/120, t^4/720) are then below 1e-26.
constexpr double kRotationVectorSeriesAngle = 1e-6;

// R = Rz(a) * Ry(b) * Rx(c). In the singular case the angle named by `zero_first` (a) or else c is
// set to 0.
Eigen::Vector3d EulerZYX(const Eigen::Matrix3d& r, bool zero_first) {
  // Column 0 is (ca cb, sa cb, -sb); row 2 is (-sb, cb sc, cb cc).
  const double cos_b = std::hypot(r(0, 0), r(1, 0));
  const double b = std::atan2(-r(2, 0), cos_b);
  double a = 0.0;
  double c = 0.0;
  if (cos_b >= kEulerSingularTolerance) {
    a = std::atan2(r(1, 0), r(0, 0));
    // Rz(a)^T R = Ry(b) Rx(c), whose row 1 is (0, cc, -sc). Taking c from it (rather than from row
    // 2 of R, which is scaled by cos b) compensates any error of a.
    const double ca = std::cos(a);
    const double sa = std::sin(a);
    c = std::atan2(sa * r(0, 2) - ca * r(1, 2), ca * r(1, 1) - sa * r(0, 1));
  } else if (zero_first) {
    // R = Ry(b) Rx(c): row 1 is (0, cc, -sc).
    c = std::atan2(-r(1, 2), r(1, 1));
  } else {
    // R = Rz(a) Ry(b): column 1 is (-sa, ca, 0).
    a = std::atan2(-r(0, 1), r(1, 1));
  }
  return {WrapToHalfOpenPi(a), b, WrapToHalfOpenPi(c)};
}

// R = Rx(a) * Ry(b) * Rz(c). In the singular case c is set to 0.
Eigen::Vector3d EulerXYZ(const Eigen::Matrix3d& r) {
  // Column 2 is (sb, -sa cb, ca cb); row 0 is (cb cc, -cb sc, sb).
  const double cos_b = std::hypot(r(1, 2), r(2, 2));
  const double b = std::atan2(r(0, 2), cos_b);
  double a = 0.0;
  double c = 0.0;
  if (cos_b >= kEulerSingularTolerance) {
    a = std::atan2(-r(1, 2), r(2, 2));
    // Rx(a)^T R = Ry(b) Rz(c), whose row 1 is (sc, cc, 0).
    const double ca = std::cos(a);
    const double sa = std::sin(a);
    c = std::atan2(ca * r(1, 0) + sa * r(2, 0), ca * r(1, 1) + sa * r(2, 1));
  } else {
    // R = Rx(a) Ry(b): column 1 is (0, ca, sa).
    a = std::atan2(r(2, 1), r(1, 1));
  }
  return {WrapToHalfOpenPi(a), b, WrapToHalfOpenPi(c)};
}

// R = Rz(a) * Ry(b) * Rz(c). In the singular case (b = 0 or pi) c is set to 0.
Eigen::Vector3d EulerZYZ(const Eigen::Matrix3d& r) {
  // Column 2 is (ca sb, sa sb, cb); row 2 is (-sb cc, sb sc, cb).
  const double sin_b = std::hypot(r(0, 2), r(1, 2));
  const double b = std::atan2(sin_b, r(2, 2));
  double a = 0.0;
  double c = 0.0;
  if (sin_b >= kEulerSingularTolerance) {
    a = std::atan2(r(1, 2), r(0, 2));
    // Rz(a)^T R = Ry(b) Rz(c), whose row 1 is (sc, cc, 0).
    const double ca = std::cos(a);
    const double sa = std::sin(a);
    c = std::atan2(ca * r(1, 0) - sa * r(0, 0), ca * r(1, 1) - sa * r(0, 1));
  } else {
    // R = Rz(a) Ry(b) with b = 0 or pi: column 1 is (-sa, ca, 0).
    a = std::atan2(-r(0, 1), r(1, 1));
  }
  return {WrapToHalfOpenPi(a), b, WrapToHalfOpenPi(c)};
}

}  // namespace

Eigen::Matrix3d RotX(double angle_rad) {
  const double c = std::cos(angle_rad);
  const double s = std::sin(angle_rad);
  Eigen::Matrix3d r;
  r << 1.0, 0.0, 0.0,  //
      0.0, c, -s,      //
      0.0, s, c;
  return r;
}

Eigen::Matrix3d RotY(double angle_rad) {
  const double c = std::cos(angle_rad);
  const double s = std::sin(angle_rad);
  Eigen::Matrix3d r;
  r << c, 0.0, s,     //
      0.0, 1.0, 0.0,  //
      -s, 0.0, c;
  return r;
}

Eigen::Matrix3d RotZ(double angle_rad) {
  const double c = std::cos(angle_rad);
  const double s = std::sin(angle_rad);
  Eigen::Matrix3d r;
  r << c, -s, 0.0,  //
      s, c, 0.0,    //
      0.0, 0.0, 1.0;
  return r;
}

Eigen::Quaterniond QuaternionFromXyzw(const std::array<double, 4>& xyzw) {
  // Eigen's constructor takes (w, x, y, z).
  return Eigen::Quaterniond(xyzw[3], xyzw[0], xyzw[1], xyzw[2]).normalized();
}

Eigen::Quaterniond QuaternionFromWxyz(const std::array<double, 4>& wxyz) {
  return Eigen::Quaterniond(wxyz[0], wxyz[1], wxyz[2], wxyz[3]).normalized();
}

Eigen::Quaterniond CanonicalQuaternion(const Eigen::Quaterniond& q) {
  Eigen::Quaterniond unit = q.normalized();
  // The first nonzero of (w, x, y, z) decides the sign.
  bool negate = false;
  for (const double component : {unit.w(), unit.x(), unit.y(), unit.z()}) {
    if (component != 0.0) {
      negate = component < 0.0;
      break;
    }
  }
  if (negate) {
    unit.coeffs() = -unit.coeffs();
  }
  // -0.0 components become +0.0, so written files do not show "-0".
  for (int i = 0; i < 4; ++i) {
    unit.coeffs()[i] += 0.0;
  }
  return unit;
}

std::array<double, 4> QuaternionToXyzw(const Eigen::Quaterniond& q) {
  const Eigen::Quaterniond c = CanonicalQuaternion(q);
  return {c.x(), c.y(), c.z(), c.w()};
}

std::array<double, 4> QuaternionToWxyz(const Eigen::Quaterniond& q) {
  const Eigen::Quaterniond c = CanonicalQuaternion(q);
  return {c.w(), c.x(), c.y(), c.z()};
}

Eigen::Matrix3d MatrixFromRotationVector(const Eigen::Vector3d& rotation_vector_rad) {
  // Rodrigues: R = I + A [r]x + B [r]x^2 with A = sin(t)/t, B = (1 - cos t)/t^2, t = |r|.
  const double angle = rotation_vector_rad.norm();
  double a = 0.0;
  double b = 0.0;
  if (angle < kRotationVectorSeriesAngle) {
    const double angle2 = angle * angle;
    a = 1.0 - angle2 / 6.0;
    b = 0.5 - angle2 / 24.0;
  } else {
    a = std::sin(angle) / angle;
    // 1 - cos t = 2 sin^2(t/2), without the cancellation of 1 - cos t for small t.
    const double half_sinc = std::sin(0.5 * angle) / angle;
    b = 2.0 * half_sinc * half_sinc;
  }
  Eigen::Matrix3d k;
  k << 0.0, -rotation_vector_rad.z(), rotation_vector_rad.y(),  //
      rotation_vector_rad.z(), 0.0, -rotation_vector_rad.x(),   //
      -rotation_vector_rad.y(), rotation_vector_rad.x(), 0.0;
  return Eigen::Matrix3d::Identity() + a * k + b * (k * k);
}

Eigen::Vector3d RotationVectorFromMatrix(const Eigen::Matrix3d& rotation) {
  // R = c I + s [u]x + (1 - c) u u^T for the unit axis u, c = cos t, s = sin t.
  const Eigen::Matrix3d& r = rotation;
  const double c = 0.5 * (r.trace() - 1.0);
  // The skew part gives s u.
  const Eigen::Vector3d sin_axis(0.5 * (r(2, 1) - r(1, 2)), 0.5 * (r(0, 2) - r(2, 0)),
                                 0.5 * (r(1, 0) - r(0, 1)));
  if (c >= 0.0) {
    // Angle t in [0, pi/2]: s = sin t >= 2t/pi, so the skew part gives the axis accurately, and
    // t / s -> 1 as t -> 0 without cancellation.
    const double s = sin_axis.norm();
    if (s == 0.0) {
      return Eigen::Vector3d::Zero();
    }
    const double angle = std::atan2(s, c);
    return sin_axis * (angle / s);
  }
  // Angle in (pi/2, pi]: s u loses the axis as s -> 0, but the symmetric part does not:
  // u u^T = (sym(R) - c I) / (1 - c), which is (R + I) / 2 at pi. Take the column with the largest
  // diagonal entry (u_i^2 >= 1/3), which is u_i u up to scale.
  const Eigen::Matrix3d outer =
      (0.5 * (r + r.transpose()) - c * Eigen::Matrix3d::Identity()) / (1.0 - c);
  Eigen::Index i = 0;
  outer.diagonal().maxCoeff(&i);
  Eigen::Vector3d axis = outer.col(i).normalized();
  // The sign of u comes from the skew part (arbitrary at exactly pi, where it is 0).
  double s = axis.dot(sin_axis);
  if (s < 0.0) {
    axis = -axis;
    s = -s;
  }
  return axis * std::atan2(s, c);
}

Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& matrix) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(matrix, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d& u = svd.matrixU();
  const Eigen::Matrix3d& v = svd.matrixV();
  Eigen::Vector3d d(1.0, 1.0, (u * v.transpose()).determinant() < 0.0 ? -1.0 : 1.0);
  return u * d.asDiagonal() * v.transpose();
}

std::string_view EulerConventionName(EulerConvention convention) {
  switch (convention) {
    case EulerConvention::kFixedXYZ:
      return "fixed_xyz";
    case EulerConvention::kIntrinsicZYX:
      return "intrinsic_zyx";
    case EulerConvention::kIntrinsicXYZ:
      return "intrinsic_xyz";
    case EulerConvention::kIntrinsicZYZ:
      return "intrinsic_zyz";
  }
  assert(false && "invalid EulerConvention");
  return "invalid";
}

Eigen::Matrix3d MatrixFromEuler(EulerConvention convention, const Eigen::Vector3d& angles_rad) {
  const double a = angles_rad[0];
  const double b = angles_rad[1];
  const double c = angles_rad[2];
  switch (convention) {
    case EulerConvention::kFixedXYZ:
      return RotZ(c) * RotY(b) * RotX(a);
    case EulerConvention::kIntrinsicZYX:
      return RotZ(a) * RotY(b) * RotX(c);
    case EulerConvention::kIntrinsicXYZ:
      return RotX(a) * RotY(b) * RotZ(c);
    case EulerConvention::kIntrinsicZYZ:
      return RotZ(a) * RotY(b) * RotZ(c);
  }
  assert(false && "invalid EulerConvention");
  return Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
}

Eigen::Vector3d EulerFromMatrix(EulerConvention convention, const Eigen::Matrix3d& rotation) {
  switch (convention) {
    case EulerConvention::kFixedXYZ: {
      // R = Rz(yaw) Ry(pitch) Rx(roll): the ZYX product with the angles reversed; the last angle
      // of kFixedXYZ (yaw) is the first of the product.
      const Eigen::Vector3d zyx = EulerZYX(rotation, /*zero_first=*/true);
      return {zyx[2], zyx[1], zyx[0]};
    }
    case EulerConvention::kIntrinsicZYX:
      return EulerZYX(rotation, /*zero_first=*/false);
    case EulerConvention::kIntrinsicXYZ:
      return EulerXYZ(rotation);
    case EulerConvention::kIntrinsicZYZ:
      return EulerZYZ(rotation);
  }
  assert(false && "invalid EulerConvention");
  return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
}

}  // namespace toolframe
