#include "toolframe/core/rigid3.h"

#include <cassert>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "toolframe/core/rotation.h"

namespace toolframe {
namespace {

// "entry (1,2) is not finite: nan" for the first non-finite entry (row-major order), if any.
template <typename Derived>
std::optional<std::string> CheckFinite(const Eigen::MatrixBase<Derived>& matrix) {
  for (Eigen::Index row = 0; row < matrix.rows(); ++row) {
    for (Eigen::Index col = 0; col < matrix.cols(); ++col) {
      if (!std::isfinite(matrix(row, col))) {
        std::ostringstream reason;
        reason << "entry (" << row << "," << col << ") is not finite: " << matrix(row, col);
        return reason.str();
      }
    }
  }
  return std::nullopt;
}

// Orthonormality and determinant of a finite 3x3 block.
std::optional<std::string> CheckFiniteRotation(const Eigen::Matrix3d& rotation, double tolerance) {
  const double orthonormality_error =
      (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthonormality_error > tolerance) {
    std::ostringstream reason;
    reason << "rotation is not orthonormal: max |R^T R - I| = " << std::scientific
           << std::setprecision(1) << orthonormality_error << " > " << std::setprecision(0)
           << tolerance;
    return reason.str();
  }
  const double determinant = rotation.determinant();
  if (determinant < 0.0) {
    std::ostringstream reason;
    reason << "determinant is " << determinant << " (a reflection, not a rotation)";
    return reason.str();
  }
  if (std::abs(determinant - 1.0) > tolerance) {
    std::ostringstream reason;
    reason << std::setprecision(10) << "determinant is " << determinant << ", not 1 (tolerance "
           << std::scientific << std::setprecision(0) << tolerance << ")";
    return reason.str();
  }
  return std::nullopt;
}

}  // namespace

Rigid3::Rigid3(const Eigen::Quaterniond& rotation_in, const Eigen::Vector3d& translation_in)
    : rotation(rotation_in.normalized()), translation(translation_in) {}

Rigid3::Rigid3(const Eigen::Matrix3d& rotation_in, const Eigen::Vector3d& translation_in)
    : rotation(Eigen::Quaterniond(rotation_in).normalized()), translation(translation_in) {}

Rigid3 Rigid3::FromMatrix(const Eigen::Matrix4d& matrix) {
  return {Eigen::Quaterniond(NearestRotation(matrix.topLeftCorner<3, 3>())),
          matrix.topRightCorner<3, 1>()};
}

Eigen::Matrix4d Rigid3::ToMatrix() const {
  Eigen::Matrix4d matrix = Eigen::Matrix4d::Identity();
  matrix.topLeftCorner<3, 3>() = RotationMatrix();
  matrix.topRightCorner<3, 1>() = translation;
  return matrix;
}

Eigen::Matrix<double, 3, 4> Rigid3::ToMatrix3x4() const {
  Eigen::Matrix<double, 3, 4> matrix;
  matrix.leftCols<3>() = RotationMatrix();
  matrix.col(3) = translation;
  return matrix;
}

Rigid3 Rigid3::Inverse() const {
  const Eigen::Quaterniond inverse_rotation = rotation.conjugate();
  return {inverse_rotation, -(inverse_rotation * translation)};
}

Rigid3 Rigid3::operator*(const Rigid3& other) const {
  // The constructor re-normalises the product, so long chains do not drift from unit norm.
  return {rotation * other.rotation, rotation * other.translation + translation};
}

std::optional<std::string> CheckRigid(const Eigen::Matrix4d& matrix, double tolerance) {
  assert(tolerance >= 0.0);
  if (auto reason = CheckFinite(matrix)) {
    return reason;
  }
  if (auto reason = CheckFiniteRotation(matrix.topLeftCorner<3, 3>(), tolerance)) {
    return reason;
  }
  const double last_row_error =
      (matrix.row(3) - Eigen::RowVector4d(0.0, 0.0, 0.0, 1.0)).cwiseAbs().maxCoeff();
  if (last_row_error > tolerance) {
    std::ostringstream reason;
    reason << std::setprecision(10) << "last row is not 0 0 0 1: it is " << matrix(3, 0) << " "
           << matrix(3, 1) << " " << matrix(3, 2) << " " << matrix(3, 3) << " (max deviation "
           << std::scientific << std::setprecision(1) << last_row_error << " > "
           << std::setprecision(0) << tolerance << ")";
    return reason.str();
  }
  return std::nullopt;
}

std::optional<std::string> CheckRotation(const Eigen::Matrix3d& rotation, double tolerance) {
  assert(tolerance >= 0.0);
  if (auto reason = CheckFinite(rotation)) {
    return reason;
  }
  return CheckFiniteRotation(rotation, tolerance);
}

double RotationAngleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  // 2 atan2(|v|, |w|) of the relative rotation: accurate over [0, pi] (unlike acos near 0 and pi),
  // independent of the norm of a and b, and of the sign of either quaternion.
  const Eigen::Quaterniond a_inverse_b = a.conjugate() * b;
  return 2.0 * std::atan2(a_inverse_b.vec().norm(), std::abs(a_inverse_b.w()));
}

}  // namespace toolframe
