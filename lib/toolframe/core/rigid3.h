// Rigid transforms with frame-explicit names (conventions.md #1, after COLMAP's Rigid3d).
//
// A Rigid3 named `a_from_b` maps coordinates of a point in frame b to frame a:
//   x_in_a = a_from_b * x_in_b,   a_from_c = a_from_b * b_from_c.
// Compose only where the names cancel. Translations are in metres.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>

namespace toolframe {

// Tolerance of the dataset and tool-file contracts for orthonormality and the last row: 1e-6.
inline constexpr double kRigidTolerance = 1e-6;

struct Rigid3 {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  // unit
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();         // metres

  Rigid3() = default;
  // The quaternion is normalised here (precondition: nonzero norm).
  Rigid3(const Eigen::Quaterniond& rotation_in, const Eigen::Vector3d& translation_in);
  // Precondition: CheckRotation(rotation_in) has no complaint. Converted with Eigen's quaternion
  // from matrix and normalised; no re-orthonormalisation (use NearestRotation or FromMatrix).
  Rigid3(const Eigen::Matrix3d& rotation_in, const Eigen::Vector3d& translation_in);

  static Rigid3 Identity() { return {}; }
  // Precondition: CheckRigid(matrix) has no complaint. The rotation is re-orthonormalised
  // (NearestRotation of the top-left 3x3 block, then the quaternion), so tiny input errors do not
  // accumulate. The last row is not read.
  static Rigid3 FromMatrix(const Eigen::Matrix4d& matrix);

  Eigen::Matrix3d RotationMatrix() const { return rotation.toRotationMatrix(); }
  Eigen::Matrix4d ToMatrix() const;
  Eigen::Matrix<double, 3, 4> ToMatrix3x4() const;
  Rigid3 Inverse() const;

  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return rotation * x + translation; }
  // The product quaternion is re-normalised, so long chains keep a unit quaternion.
  Rigid3 operator*(const Rigid3& other) const;
};

// Why `matrix` is not a rigid transform, or nullopt when it is: every entry finite, rotation part
// orthonormal (max |R^T R - I| <= tolerance) with determinant +1 (within tolerance), last row 0 0 0
// 1 (within tolerance), checked in that order. The reason names the violated property and the
// measured value: "entry (1,2) is not finite: nan" (row, column, zero-based),
// "rotation is not orthonormal: max |R^T R - I| = 3.1e-03 > 1e-06",
// "determinant is -1 (a reflection, not a rotation)", "last row is not 0 0 0 1: it is ...".
std::optional<std::string> CheckRigid(const Eigen::Matrix4d& matrix,
                                      double tolerance = kRigidTolerance);
// Same for a 3x3 rotation matrix.
std::optional<std::string> CheckRotation(const Eigen::Matrix3d& rotation,
                                         double tolerance = kRigidTolerance);

// Angle of the relative rotation between a and b, radians in [0, pi]; accurate near 0 and pi, and
// the same for q and -q (the norms of a and b do not matter either).
double RotationAngleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

}  // namespace toolframe
