// Rotation conventions, converted only at the I/O boundary (conventions.md #1).
//
// Every representation toolframe reads or writes, each with its component order in its name. Inside
// the code rotations are Eigen::Quaterniond or Eigen::Matrix3d; angles are radians.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <string_view>

namespace toolframe {

// Elementary rotations about the coordinate axes (right-handed, active): RotZ(pi/2) maps x to y,
// RotX(pi/2) maps y to z, RotY(pi/2) maps z to x.
Eigen::Matrix3d RotX(double angle_rad);
Eigen::Matrix3d RotY(double angle_rad);
Eigen::Matrix3d RotZ(double angle_rad);

// Quaternions with the component order spelled out. The To* functions return the canonical sign
// (scalar part >= 0; when it is 0, the first nonzero vector component > 0) and a unit quaternion.
// The From* functions normalise; callers check the norm first when the input must be unit. A zero
// quaternion stays zero (Eigen's normalized()), which is not a rotation: callers reject it first.
Eigen::Quaterniond QuaternionFromXyzw(const std::array<double, 4>& xyzw);
Eigen::Quaterniond QuaternionFromWxyz(const std::array<double, 4>& wxyz);
std::array<double, 4> QuaternionToXyzw(const Eigen::Quaterniond& q);
std::array<double, 4> QuaternionToWxyz(const Eigen::Quaterniond& q);
Eigen::Quaterniond CanonicalQuaternion(const Eigen::Quaterniond& q);

// Rotation vector (axis * angle, radians, angle in [0, pi]): the UR and OpenCV (Rodrigues) form.
// RotationVectorFromMatrix is accurate near 0 and near pi (where the axis is taken from the
// symmetric part of R, not from its skew part), so a 180 degree rotation round-trips. At exactly pi
// the sign of the axis is arbitrary (both signs give the same matrix). MatrixFromRotationVector
// takes any angle (it need not be in [0, pi]) and is exact to rounding for tiny vectors (Taylor
// series). Precondition of the *FromMatrix functions here: `rotation` is a rotation (CheckRotation
// in rigid3.h has no complaint); NaN in gives NaN out.
Eigen::Matrix3d MatrixFromRotationVector(const Eigen::Vector3d& rotation_vector_rad);
Eigen::Vector3d RotationVectorFromMatrix(const Eigen::Matrix3d& rotation);

// The rotation nearest to `matrix` in the Frobenius norm (the orthogonal factor of its polar
// decomposition, from the SVD M = U S V^T as U diag(1, 1, det(U V^T)) V^T). Re-orthonormalises a
// matrix read from a file or accumulated in floating point. Precondition: finite entries.
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& matrix);

// Euler conventions robot vendors use. Angles are (a, b, c) in the order the name gives them.
enum class EulerConvention {
  // Fixed (extrinsic) axes X then Y then Z, angles (roll about x, pitch about y, yaw about z):
  // R = Rz(yaw) * Ry(pitch) * Rx(roll). URDF rpy, FANUC W,P,R, Yaskawa Rx,Ry,Rz.
  kFixedXYZ,
  // Intrinsic (moving) axes Z, Y', X'', angles (a about z, b about y', c about x''):
  // R = Rz(a) * Ry(b) * Rx(c). KUKA A,B,C. The same matrix as kFixedXYZ with the angles reversed.
  kIntrinsicZYX,
  // Intrinsic X, Y', Z'', angles (a, b, c): R = Rx(a) * Ry(b) * Rz(c). Staubli Rx,Ry,Rz.
  kIntrinsicXYZ,
  // Intrinsic Z, Y', Z'', angles (a, b, c): R = Rz(a) * Ry(b) * Rz(c).
  kIntrinsicZYZ,
};

// "fixed_xyz", "intrinsic_zyx", "intrinsic_xyz", "intrinsic_zyz".
std::string_view EulerConventionName(EulerConvention convention);

// EulerFromMatrix treats `rotation` as singular when cos(middle angle) (Tait-Bryan) or
// sin(middle angle) (ZYZ) is below this. Away from the singularity the returned angles reproduce
// the matrix to rounding error (the last angle is computed from the matrix with the first angle
// already removed, so errors of the first angle are compensated even when cos(middle) is tiny).
// In the singular case the dropped degree of freedom costs at most about 2 * this per entry.
inline constexpr double kEulerSingularTolerance = 1e-10;

Eigen::Matrix3d MatrixFromEuler(EulerConvention convention, const Eigen::Vector3d& angles_rad);
// The angles of `rotation` in `convention`, with the middle angle in [-pi/2, pi/2] (Tait-Bryan) or
// [0, pi] (ZYZ) and the others in (-pi, pi]. At the singularity (middle angle +-pi/2 for
// Tait-Bryan, 0 or pi for ZYZ) only a sum or difference of the outer angles is determined: the last
// angle is set to 0 and the first carries the whole rotation. MatrixFromEuler of the result equals
// `rotation` always (to rounding error, or to 2 * kEulerSingularTolerance per entry in the
// singular case). For kFixedXYZ the last angle is yaw (as ROS tf's getRPY does); for kIntrinsicZYX
// it is the angle about x'', so the two disagree in the singular case only.
Eigen::Vector3d EulerFromMatrix(EulerConvention convention, const Eigen::Matrix3d& rotation);

}  // namespace toolframe
