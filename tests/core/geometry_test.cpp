// Tests of rotation.h and rigid3.h against independent formulas: elementary matrices and the
// quaternion-to-matrix and Rodrigues formulas written out here, Eigen::AngleAxisd, Eigen's general
// 4x4 inverse, and acos of the trace. Matrices are compared, never Euler angles (they are not
// unique). Each test seeds its own std::mt19937 with the fixed seed it states. The worst error of
// every conversion is printed ("[  worst   ] ...") and recorded as a test property.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "toolframe/core/rigid3.h"
#include "toolframe/core/rotation.h"

namespace toolframe {
namespace {

constexpr double kPi = std::numbers::pi;

// Random rotations per conversion: enough to hit every branch of the conversions (for example the
// four branches of Eigen's matrix-to-quaternion and both branches of RotationVectorFromMatrix)
// many times.
constexpr int kSamples = 5000;

// Every conversion is a few dozen floating-point operations on numbers of magnitude <= 1 (unit
// quaternions, entries of rotation matrices, angles <= pi), so round-trip errors are a few ulp
// (~1e-15). 1e-13 leaves two orders of margin for libm differences, while a wrong sign, axis order
// or branch gives an O(1) error and a badly conditioned formula (acos near 0, the skew part near
// pi, uncompensated Euler angles near gimbal lock) gives 1e-8 or worse.
constexpr double kRoundTripTolerance = 1e-13;

// The brief's bound for EulerFromMatrix at and near gimbal lock.
constexpr double kGimbalLockMatrixTolerance = 1e-9;

std::vector<EulerConvention> AllConventions() {
  return {EulerConvention::kFixedXYZ, EulerConvention::kIntrinsicZYX,
          EulerConvention::kIntrinsicXYZ, EulerConvention::kIntrinsicZYZ};
}

// ---- Independent references, written out here ------------------------------------------------

Eigen::Matrix3d HandRotX(double t) {
  Eigen::Matrix3d m;
  m << 1.0, 0.0, 0.0,                  //
      0.0, std::cos(t), -std::sin(t),  //
      0.0, std::sin(t), std::cos(t);
  return m;
}

Eigen::Matrix3d HandRotY(double t) {
  Eigen::Matrix3d m;
  m << std::cos(t), 0.0, std::sin(t),  //
      0.0, 1.0, 0.0,                   //
      -std::sin(t), 0.0, std::cos(t);
  return m;
}

Eigen::Matrix3d HandRotZ(double t) {
  Eigen::Matrix3d m;
  m << std::cos(t), -std::sin(t), 0.0,  //
      std::sin(t), std::cos(t), 0.0,    //
      0.0, 0.0, 1.0;
  return m;
}

// The products documented in rotation.h, written with the hand-made elementary matrices.
Eigen::Matrix3d HandEuler(EulerConvention convention, const Eigen::Vector3d& angles) {
  const double a = angles[0];
  const double b = angles[1];
  const double c = angles[2];
  switch (convention) {
    case EulerConvention::kFixedXYZ:  // (roll, pitch, yaw): Rz(yaw) Ry(pitch) Rx(roll)
      return HandRotZ(c) * HandRotY(b) * HandRotX(a);
    case EulerConvention::kIntrinsicZYX:
      return HandRotZ(a) * HandRotY(b) * HandRotX(c);
    case EulerConvention::kIntrinsicXYZ:
      return HandRotX(a) * HandRotY(b) * HandRotZ(c);
    case EulerConvention::kIntrinsicZYZ:
      return HandRotZ(a) * HandRotY(b) * HandRotZ(c);
  }
  ADD_FAILURE() << "unknown convention";
  return Eigen::Matrix3d::Zero();
}

// Rotation matrix of the unit quaternion w + xi + yj + zk (Hamilton), the textbook formula.
Eigen::Matrix3d QuaternionFormula(double w, double x, double y, double z) {
  Eigen::Matrix3d m;
  m << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return m;
}

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d k;
  k << 0.0, -v.z(), v.y(),  //
      v.z(), 0.0, -v.x(),   //
      -v.y(), v.x(), 0.0;
  return k;
}

// Rodrigues' formula R = I + sin(t) K + (1 - cos t) K^2, K = [axis]x, |axis| = 1.
Eigen::Matrix3d RodriguesFormula(const Eigen::Vector3d& unit_axis, double angle) {
  const Eigen::Matrix3d k = Skew(unit_axis);
  return Eigen::Matrix3d::Identity() + std::sin(angle) * k + (1.0 - std::cos(angle)) * k * k;
}

// ---- Random samples ----------------------------------------------------------------------------

struct UnitQuaternion {
  double w, x, y, z;  // w >= 0
  Eigen::Matrix3d Matrix() const { return QuaternionFormula(w, x, y, z); }
};

// A normalised 4D Gaussian is uniform on S^3, so its rotation is uniform (Haar) on SO(3).
UnitQuaternion RandomUnitQuaternion(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  for (;;) {
    const double w = normal(rng);
    const double x = normal(rng);
    const double y = normal(rng);
    const double z = normal(rng);
    const double norm = std::sqrt(w * w + x * x + y * y + z * z);
    if (norm < 1e-3) {
      continue;  // avoid amplifying rounding in the normalisation
    }
    const double sign = w < 0.0 ? -1.0 : 1.0;
    return {sign * w / norm, sign * x / norm, sign * y / norm, sign * z / norm};
  }
}

Eigen::Vector3d RandomUnitVector(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  for (;;) {
    const Eigen::Vector3d v(normal(rng), normal(rng), normal(rng));
    if (v.norm() > 1e-3) {
      return v.normalized();
    }
  }
}

Eigen::Vector3d RandomVector(std::mt19937& rng, double half_range) {
  std::uniform_real_distribution<double> uniform(-half_range, half_range);
  return {uniform(rng), uniform(rng), uniform(rng)};
}

template <typename A, typename B>
double MaxAbsDiff(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

// The largest error of one conversion, printed and recorded as a test property when reported.
class Worst {
 public:
  explicit Worst(std::string name) : name_(std::move(name)) {}
  void Add(double error) { worst_ = std::max(worst_, error); }
  double value() const { return worst_; }
  void Report() const {
    std::ostringstream text;
    text.precision(3);
    text << std::scientific << worst_;
    std::cout << "[  worst   ] " << name_ << " = " << text.str() << std::endl;
    ::testing::Test::RecordProperty(name_, text.str());
  }

 private:
  std::string name_;
  double worst_ = 0.0;
};

void ExpectEulerRanges(EulerConvention convention, const Eigen::Vector3d& angles) {
  const std::string name(EulerConventionName(convention));
  EXPECT_GT(angles[0], -kPi) << name;
  EXPECT_LE(angles[0], kPi) << name;
  EXPECT_GT(angles[2], -kPi) << name;
  EXPECT_LE(angles[2], kPi) << name;
  if (convention == EulerConvention::kIntrinsicZYZ) {
    EXPECT_GE(angles[1], 0.0) << name;
    EXPECT_LE(angles[1], kPi) << name;
  } else {
    EXPECT_GE(angles[1], -kPi / 2) << name;
    EXPECT_LE(angles[1], kPi / 2) << name;
  }
}

// ---- Elementary rotations ----------------------------------------------------------------------

TEST(ElementaryRotation, MatchesHandWrittenMatricesAndAngleAxis) {
  std::mt19937 rng(20240101);  // fixed seed
  std::uniform_real_distribution<double> angle_rad(-10.0, 10.0);
  Worst worst("elementary_vs_angle_axis");
  for (int i = 0; i < kSamples; ++i) {
    const double t = angle_rad(rng);
    // Same cos and sin values as the hand-written matrices; only the layout can differ, so this
    // is exact up to the last bit.
    EXPECT_LE(MaxAbsDiff(RotX(t), HandRotX(t)), 1e-15);
    EXPECT_LE(MaxAbsDiff(RotY(t), HandRotY(t)), 1e-15);
    EXPECT_LE(MaxAbsDiff(RotZ(t), HandRotZ(t)), 1e-15);
    // Eigen goes through the half-angle quaternion: a few ulp.
    const double ex = MaxAbsDiff(RotX(t), Eigen::AngleAxisd(t, Eigen::Vector3d::UnitX()).matrix());
    const double ey = MaxAbsDiff(RotY(t), Eigen::AngleAxisd(t, Eigen::Vector3d::UnitY()).matrix());
    const double ez = MaxAbsDiff(RotZ(t), Eigen::AngleAxisd(t, Eigen::Vector3d::UnitZ()).matrix());
    EXPECT_LE(ex, kRoundTripTolerance);
    EXPECT_LE(ey, kRoundTripTolerance);
    EXPECT_LE(ez, kRoundTripTolerance);
    worst.Add(std::max({ex, ey, ez}));
  }
  worst.Report();
}

TEST(ElementaryRotation, IsRightHandedAndActive) {
  // cos(pi/2) in double is 6e-17, hence 1e-15.
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  EXPECT_LE(MaxAbsDiff(RotZ(kPi / 2) * x, y), 1e-15);
  EXPECT_LE(MaxAbsDiff(RotX(kPi / 2) * y, z), 1e-15);
  EXPECT_LE(MaxAbsDiff(RotY(kPi / 2) * z, x), 1e-15);
}

// ---- Quaternions -------------------------------------------------------------------------------

TEST(Quaternion, ComponentOrderOfXyzwAndWxyz) {
  // An asymmetric unit quaternion, so any permutation of the components is visible.
  const double n = std::sqrt(0.1 * 0.1 + 0.2 * 0.2 + 0.3 * 0.3 + 0.9 * 0.9);
  const double w = 0.9 / n, x = 0.1 / n, y = 0.2 / n, z = 0.3 / n;
  const Eigen::Quaterniond from_xyzw = QuaternionFromXyzw({0.1, 0.2, 0.3, 0.9});
  const Eigen::Quaterniond from_wxyz = QuaternionFromWxyz({0.9, 0.1, 0.2, 0.3});
  // Normalisation: a division and a square root, a few ulp.
  for (const Eigen::Quaterniond& q : {from_xyzw, from_wxyz}) {
    EXPECT_NEAR(q.w(), w, 1e-15);
    EXPECT_NEAR(q.x(), x, 1e-15);
    EXPECT_NEAR(q.y(), y, 1e-15);
    EXPECT_NEAR(q.z(), z, 1e-15);
    EXPECT_LE(MaxAbsDiff(q.toRotationMatrix(), QuaternionFormula(w, x, y, z)), kRoundTripTolerance);
  }
  const std::array<double, 4> xyzw = QuaternionToXyzw(from_wxyz);
  const std::array<double, 4> wxyz = QuaternionToWxyz(from_xyzw);
  EXPECT_NEAR(xyzw[0], x, 1e-15);
  EXPECT_NEAR(xyzw[3], w, 1e-15);
  EXPECT_NEAR(wxyz[0], w, 1e-15);
  EXPECT_NEAR(wxyz[3], z, 1e-15);

  // A documented example: xyzw (0, 0, sin 45deg, cos 45deg) is 90 degrees about z, mapping x to y.
  const Eigen::Quaterniond quarter_z =
      QuaternionFromXyzw({0.0, 0.0, std::sin(kPi / 4), std::cos(kPi / 4)});
  EXPECT_LE(MaxAbsDiff(quarter_z * Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY()), 1e-15);
}

TEST(Quaternion, FromNormalises) {
  const Eigen::Quaterniond q = QuaternionFromWxyz({2.0, 0.0, 0.0, 0.0});
  EXPECT_EQ(q.coeffs(), Eigen::Quaterniond::Identity().coeffs());
  const Eigen::Quaterniond p = QuaternionFromXyzw({1.0, 2.0, 3.0, 4.0});
  EXPECT_NEAR(p.norm(), 1.0, 1e-15);  // one rounding of the norm
  EXPECT_NEAR(p.x() * std::sqrt(30.0), 1.0, 1e-15);
  EXPECT_NEAR(p.w() * std::sqrt(30.0), 4.0, 1e-14);
}

TEST(Quaternion, CanonicalSignIncludingTies) {
  struct Case {
    std::array<double, 4> wxyz_in;
    std::array<double, 4> wxyz_expected;
  };
  const std::vector<Case> cases = {
      {{-1.0, 0.0, 0.0, 0.0}, {1.0, 0.0, 0.0, 0.0}},
      {{-0.6, 0.8, 0.0, 0.0}, {0.6, -0.8, 0.0, 0.0}},
      {{0.6, -0.8, 0.0, 0.0}, {0.6, -0.8, 0.0, 0.0}},
      // Scalar part 0: the first nonzero vector component decides.
      {{0.0, -1.0, 0.0, 0.0}, {0.0, 1.0, 0.0, 0.0}},
      {{-0.0, -1.0, 0.0, 0.0}, {0.0, 1.0, 0.0, 0.0}},
      {{0.0, 0.0, -1.0, 0.0}, {0.0, 0.0, 1.0, 0.0}},
      {{0.0, 0.0, 0.0, -1.0}, {0.0, 0.0, 0.0, 1.0}},
      {{0.0, 0.0, -0.6, 0.8}, {0.0, 0.0, 0.6, -0.8}},
      {{0.0, 0.6, -0.8, 0.0}, {0.0, 0.6, -0.8, 0.0}},
      {{0.0, -0.0, 0.8, -0.6}, {0.0, 0.0, 0.8, -0.6}},
  };
  for (const Case& c : cases) {
    const Eigen::Quaterniond q(c.wxyz_in[0], c.wxyz_in[1], c.wxyz_in[2], c.wxyz_in[3]);
    const std::array<double, 4> out = QuaternionToWxyz(q);
    for (int i = 0; i < 4; ++i) {
      // Components like 0.6 and 0.8 have norm 1 only to rounding: one normalisation, 1e-15.
      EXPECT_NEAR(out[i], c.wxyz_expected[i], 1e-15) << "case w=" << c.wxyz_in[0] << " i=" << i;
      EXPECT_FALSE(std::signbit(out[i]) && out[i] == 0.0) << "-0 written at " << i;
    }
  }

  std::mt19937 rng(7);  // fixed seed
  for (int i = 0; i < kSamples; ++i) {
    const UnitQuaternion u = RandomUnitQuaternion(rng);
    const Eigen::Quaterniond q(u.w, u.x, u.y, u.z);
    const Eigen::Quaterniond minus_q(-u.w, -u.x, -u.y, -u.z);
    const std::array<double, 4> a = QuaternionToWxyz(q);
    const std::array<double, 4> b = QuaternionToWxyz(minus_q);
    EXPECT_EQ(a, b);
    EXPECT_GE(a[0], 0.0);
    EXPECT_EQ(CanonicalQuaternion(minus_q).coeffs(), CanonicalQuaternion(q).coeffs());
  }
}

TEST(Quaternion, RandomMatrixRoundTripBothOrders) {
  std::mt19937 rng(11);  // fixed seed
  Worst worst_components("matrix_to_quaternion_components");
  Worst worst_xyzw("matrix_to_xyzw_to_matrix");
  Worst worst_wxyz("matrix_to_wxyz_to_matrix");
  for (int i = 0; i < kSamples; ++i) {
    const UnitQuaternion u = RandomUnitQuaternion(rng);
    const Eigen::Matrix3d rotation = u.Matrix();
    // Matrix to quaternion as the toolkit does it (Rigid3), then to each array order.
    const Eigen::Quaterniond q = Rigid3(rotation, Eigen::Vector3d::Zero()).rotation;
    const std::array<double, 4> xyzw = QuaternionToXyzw(q);
    const std::array<double, 4> wxyz = QuaternionToWxyz(q);
    // The arrays hold the sampled quaternion (canonical sign: u.w >= 0 and is never ~0 here).
    const double component_error =
        std::max({std::abs(xyzw[0] - u.x), std::abs(xyzw[1] - u.y), std::abs(xyzw[2] - u.z),
                  std::abs(xyzw[3] - u.w), std::abs(wxyz[0] - u.w), std::abs(wxyz[1] - u.x),
                  std::abs(wxyz[2] - u.y), std::abs(wxyz[3] - u.z)});
    if (u.w > 1e-6) {
      EXPECT_LE(component_error, kRoundTripTolerance);
      worst_components.Add(component_error);
    }
    // And back to a matrix, through the toolkit and through the written-out formula.
    const Eigen::Quaterniond back_xyzw = QuaternionFromXyzw(xyzw);
    const Eigen::Quaterniond back_wxyz = QuaternionFromWxyz(wxyz);
    const double error_xyzw =
        std::max(MaxAbsDiff(back_xyzw.toRotationMatrix(), rotation),
                 MaxAbsDiff(QuaternionFormula(xyzw[3], xyzw[0], xyzw[1], xyzw[2]), rotation));
    const double error_wxyz =
        std::max(MaxAbsDiff(back_wxyz.toRotationMatrix(), rotation),
                 MaxAbsDiff(QuaternionFormula(wxyz[0], wxyz[1], wxyz[2], wxyz[3]), rotation));
    EXPECT_LE(error_xyzw, kRoundTripTolerance);
    EXPECT_LE(error_wxyz, kRoundTripTolerance);
    worst_xyzw.Add(error_xyzw);
    worst_wxyz.Add(error_wxyz);
  }
  worst_components.Report();
  worst_xyzw.Report();
  worst_wxyz.Report();
}

TEST(Quaternion, HalfTurnsAboutAxes) {
  // Exactly representable half turns: the quaternion is exactly (0, axis), and the scalar part 0
  // makes the tie rule decide the sign.
  const std::vector<std::pair<Eigen::Matrix3d, std::array<double, 4>>> cases = {
      {Eigen::Vector3d(1, -1, -1).asDiagonal(), {0.0, 1.0, 0.0, 0.0}},
      {Eigen::Vector3d(-1, 1, -1).asDiagonal(), {0.0, 0.0, 1.0, 0.0}},
      {Eigen::Vector3d(-1, -1, 1).asDiagonal(), {0.0, 0.0, 0.0, 1.0}},
  };
  for (const auto& [rotation, expected_wxyz] : cases) {
    const std::array<double, 4> wxyz =
        QuaternionToWxyz(Rigid3(rotation, Eigen::Vector3d::Zero()).rotation);
    EXPECT_EQ(wxyz, expected_wxyz);
  }
  // Random axes: R = 2 a a^T - I. The quaternion is +-(0, a) up to rounding, and round-trips.
  std::mt19937 rng(13);  // fixed seed
  Worst worst("half_turn_matrix_to_quaternion_to_matrix");
  for (int i = 0; i < kSamples; ++i) {
    const Eigen::Vector3d axis = RandomUnitVector(rng);
    const Eigen::Matrix3d rotation = 2.0 * axis * axis.transpose() - Eigen::Matrix3d::Identity();
    const std::array<double, 4> wxyz =
        QuaternionToWxyz(Rigid3(rotation, Eigen::Vector3d::Zero()).rotation);
    EXPECT_LE(std::abs(wxyz[0]), kRoundTripTolerance);
    const Eigen::Vector3d vector_part(wxyz[1], wxyz[2], wxyz[3]);
    EXPECT_LE(std::min((vector_part - axis).norm(), (vector_part + axis).norm()),
              kRoundTripTolerance);
    const double error =
        MaxAbsDiff(QuaternionFormula(wxyz[0], wxyz[1], wxyz[2], wxyz[3]), rotation);
    EXPECT_LE(error, kRoundTripTolerance);
    worst.Add(error);
  }
  worst.Report();
}

// ---- Rotation vectors --------------------------------------------------------------------------

TEST(RotationVector, MatrixMatchesRodriguesAndAngleAxis) {
  std::mt19937 rng(17);                                              // fixed seed
  std::uniform_real_distribution<double> angle_rad(0.0, 3.0 * kPi);  // beyond pi on purpose
  Worst worst("rotation_vector_to_matrix_vs_rodrigues");
  for (int i = 0; i < kSamples; ++i) {
    const Eigen::Vector3d axis = RandomUnitVector(rng);
    const double angle = angle_rad(rng);
    const Eigen::Matrix3d rotation = MatrixFromRotationVector(angle * axis);
    const double error = std::max(MaxAbsDiff(rotation, RodriguesFormula(axis, angle)),
                                  MaxAbsDiff(rotation, Eigen::AngleAxisd(angle, axis).matrix()));
    EXPECT_LE(error, kRoundTripTolerance);
    worst.Add(error);
  }
  worst.Report();
}

TEST(RotationVector, RandomMatrixRoundTrip) {
  std::mt19937 rng(19);  // fixed seed
  Worst worst_vector("matrix_to_rotation_vector_components");
  Worst worst_matrix("matrix_to_rotation_vector_to_matrix");
  for (int i = 0; i < kSamples; ++i) {
    const UnitQuaternion u = RandomUnitQuaternion(rng);
    const Eigen::Matrix3d rotation = u.Matrix();
    const Eigen::Vector3d rotation_vector = RotationVectorFromMatrix(rotation);
    EXPECT_LE(rotation_vector.norm(), kPi + 1e-15);
    // Expected from the quaternion: angle 2 atan2(|v|, w) in [0, pi] (w >= 0), axis v / |v|.
    const Eigen::Vector3d v(u.x, u.y, u.z);
    const double angle = 2.0 * std::atan2(v.norm(), u.w);
    const Eigen::Vector3d expected = angle * v.normalized();
    if (angle < kPi - 1e-6) {  // unique there; at pi both signs are right
      const double vector_error = (rotation_vector - expected).cwiseAbs().maxCoeff();
      EXPECT_LE(vector_error, kRoundTripTolerance);
      worst_vector.Add(vector_error);
    }
    const double matrix_error =
        std::max(MaxAbsDiff(MatrixFromRotationVector(rotation_vector), rotation),
                 MaxAbsDiff(RodriguesFormula(rotation_vector.normalized(), rotation_vector.norm()),
                            rotation));
    EXPECT_LE(matrix_error, kRoundTripTolerance);
    worst_matrix.Add(matrix_error);
  }
  worst_vector.Report();
  worst_matrix.Report();
}

TEST(RotationVector, HalfTurnsRoundTrip) {
  std::vector<Eigen::Vector3d> axes = {
      Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(),
      // Ties between diagonal entries of (R + I) / 2, and negative components.
      Eigen::Vector3d(1, 1, 0).normalized(), Eigen::Vector3d(1, -1, 0).normalized(),
      Eigen::Vector3d(0, -1, 1).normalized(), Eigen::Vector3d(1, 1, 1).normalized(),
      Eigen::Vector3d(-1, 1, -1).normalized()};
  std::mt19937 rng(23);  // fixed seed
  for (int i = 0; i < kSamples; ++i) {
    axes.push_back(RandomUnitVector(rng));
  }
  Worst worst("half_turn_matrix_to_rotation_vector_to_matrix");
  for (const Eigen::Vector3d& axis : axes) {
    // Exactly a half turn, written out: R = 2 a a^T - I (Rodrigues at pi).
    const Eigen::Matrix3d rotation = 2.0 * axis * axis.transpose() - Eigen::Matrix3d::Identity();
    const Eigen::Vector3d rotation_vector = RotationVectorFromMatrix(rotation);
    EXPECT_NEAR(rotation_vector.norm(), kPi, kRoundTripTolerance);
    const Eigen::Vector3d direction = rotation_vector.normalized();
    EXPECT_LE(std::min((direction - axis).norm(), (direction + axis).norm()), kRoundTripTolerance)
        << axis.transpose();
    const double error = MaxAbsDiff(MatrixFromRotationVector(rotation_vector), rotation);
    EXPECT_LE(error, kRoundTripTolerance) << axis.transpose();
    worst.Add(error);
  }
  worst.Report();
}

TEST(RotationVector, NearHalfTurn) {
  std::mt19937 rng(29);  // fixed seed
  Worst worst_vector("near_half_turn_rotation_vector_components");
  Worst worst_matrix("near_half_turn_matrix_round_trip");
  for (int k = 1; k <= 15; ++k) {
    const double angle = kPi - std::pow(10.0, -k);
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector3d axis = RandomUnitVector(rng);
      const Eigen::Matrix3d rotation = RodriguesFormula(axis, angle);
      const Eigen::Vector3d rotation_vector = RotationVectorFromMatrix(rotation);
      // Unique (angle < pi) and well conditioned through the symmetric part: absolute error of a
      // few ulp of pi. The skew part alone would give the axis only to ~1e-16 / 10^-k.
      const double vector_error = (rotation_vector - angle * axis).cwiseAbs().maxCoeff();
      EXPECT_LE(vector_error, kRoundTripTolerance) << "angle = pi - 1e-" << k;
      worst_vector.Add(vector_error);
      const double matrix_error = MaxAbsDiff(MatrixFromRotationVector(rotation_vector), rotation);
      EXPECT_LE(matrix_error, kRoundTripTolerance);
      worst_matrix.Add(matrix_error);
    }
  }
  worst_vector.Report();
  worst_matrix.Report();
}

TEST(RotationVector, NearZero) {
  EXPECT_EQ(RotationVectorFromMatrix(Eigen::Matrix3d::Identity()), Eigen::Vector3d::Zero());
  EXPECT_EQ(MatrixFromRotationVector(Eigen::Vector3d::Zero()), Eigen::Matrix3d::Identity());
  std::mt19937 rng(31);  // fixed seed
  Worst worst_relative("near_zero_rotation_vector_relative_error");
  Worst worst_matrix("near_zero_matrix_vs_rodrigues");
  for (int k = 0; k <= 300; k += 3) {
    const double angle = std::pow(10.0, -k);
    for (int i = 0; i < 20; ++i) {
      const Eigen::Vector3d rotation_vector = angle * RandomUnitVector(rng);
      const Eigen::Matrix3d rotation = MatrixFromRotationVector(rotation_vector);
      // The off-diagonal entries carry the angle with relative precision, so the round trip is
      // accurate relative to |r| (a few ulp), down to 1e-300.
      const double relative_error =
          (RotationVectorFromMatrix(rotation) - rotation_vector).norm() / angle;
      EXPECT_LE(relative_error, kRoundTripTolerance) << "angle 1e-" << k;
      worst_relative.Add(relative_error);
      // Against the written-out formula (1 - cos t suffers cancellation there, but only in the
      // second-order term: absolute error ~1e-16).
      const double matrix_error =
          MaxAbsDiff(rotation, RodriguesFormula(rotation_vector.normalized(), angle));
      EXPECT_LE(matrix_error, kRoundTripTolerance);
      worst_matrix.Add(matrix_error);
    }
  }
  // Either side of the Taylor-series switch (1e-6 rad) agree with AngleAxisd.
  for (const double angle : {1e-6 * (1 - 1e-9), 1e-6, 1e-6 * (1 + 1e-9), 1e-4, 1e-3}) {
    const Eigen::Vector3d axis = RandomUnitVector(rng);
    EXPECT_LE(
        MaxAbsDiff(MatrixFromRotationVector(angle * axis), Eigen::AngleAxisd(angle, axis).matrix()),
        1e-15);  // entries are 1 - O(t^2) and O(t): a few ulp of 1
  }
  worst_relative.Report();
  worst_matrix.Report();
}

// ---- Euler angles ------------------------------------------------------------------------------

TEST(Euler, MatrixFromEulerMatchesHandWrittenProducts) {
  std::mt19937 rng(37);                                                 // fixed seed
  std::uniform_real_distribution<double> angle_rad(-2 * kPi, 2 * kPi);  // any angles, not ranges
  Worst worst("euler_to_matrix_vs_hand_product");
  for (int i = 0; i < kSamples; ++i) {
    const Eigen::Vector3d angles(angle_rad(rng), angle_rad(rng), angle_rad(rng));
    for (const EulerConvention convention : AllConventions()) {
      const double error =
          MaxAbsDiff(MatrixFromEuler(convention, angles), HandEuler(convention, angles));
      EXPECT_LE(error, kRoundTripTolerance) << EulerConventionName(convention);
      worst.Add(error);
    }
    // The textbook yaw-pitch-roll matrix, expanded (independent of the factor order above).
    const double ca = std::cos(angles[0]), sa = std::sin(angles[0]);
    const double cb = std::cos(angles[1]), sb = std::sin(angles[1]);
    const double cc = std::cos(angles[2]), sc = std::sin(angles[2]);
    Eigen::Matrix3d zyx;
    zyx << ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc,  //
        sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc,     //
        -sb, cb * sc, cb * cc;
    EXPECT_LE(MaxAbsDiff(MatrixFromEuler(EulerConvention::kIntrinsicZYX, angles), zyx),
              kRoundTripTolerance);
  }
  worst.Report();
}

TEST(Euler, RandomMatrixRoundTripAndRanges) {
  std::mt19937 rng(41);  // fixed seed
  for (const EulerConvention convention : AllConventions()) {
    Worst worst("matrix_to_euler_to_matrix_" + std::string(EulerConventionName(convention)));
    for (int i = 0; i < kSamples; ++i) {
      const Eigen::Matrix3d rotation = RandomUnitQuaternion(rng).Matrix();
      const Eigen::Vector3d angles = EulerFromMatrix(convention, rotation);
      ExpectEulerRanges(convention, angles);
      const double error = std::max(MaxAbsDiff(MatrixFromEuler(convention, angles), rotation),
                                    MaxAbsDiff(HandEuler(convention, angles), rotation));
      EXPECT_LE(error, kRoundTripTolerance) << EulerConventionName(convention);
      worst.Add(error);
    }
    worst.Report();
  }
}

// Round trip of matrices built at and near the singularity of `convention`, where the middle
// angle is `middle_rad`. Returns the worst error; checks ranges, the bound of rotation.h, and the
// "last angle 0" rule when `expect_singular`.
double CheckNearSingular(EulerConvention convention, double middle_rad, bool expect_singular,
                         std::mt19937& rng) {
  std::uniform_real_distribution<double> outer_rad(-kPi, kPi);
  // How far the matrix is from the singularity: cos(middle) for Tait-Bryan, sin for ZYZ.
  const double distance = convention == EulerConvention::kIntrinsicZYZ
                              ? std::abs(std::sin(middle_rad))
                              : std::abs(std::cos(middle_rad));
  // rotation.h: rounding error away from the singularity (with a margin of 2x the threshold for
  // the classification of borderline matrices), at most 2 * distance per entry within it.
  const double bound = distance > 2 * kEulerSingularTolerance ? kRoundTripTolerance
                                                              : 2 * distance + kRoundTripTolerance;
  double worst = 0.0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d angles(outer_rad(rng), middle_rad, outer_rad(rng));
    // A detour through a random rotation Q, (R Q) Q^T, gives every entry an absolute rounding
    // error ~1e-16, as a matrix from a file or a computation has. (The elementary-matrix product
    // alone gives the entries scaled by cos(middle) with relative precision, which would hide
    // uncompensated formulas: their error is ~1e-16 / cos(middle).)
    const Eigen::Matrix3d detour = RandomUnitQuaternion(rng).Matrix();
    const Eigen::Matrix3d rotation =
        Eigen::Matrix3d(HandEuler(convention, angles) * detour) * detour.transpose();
    const Eigen::Vector3d recovered = EulerFromMatrix(convention, rotation);
    ExpectEulerRanges(convention, recovered);
    if (expect_singular) {
      EXPECT_EQ(recovered[2], 0.0) << EulerConventionName(convention) << " middle " << middle_rad;
    }
    const double error = MaxAbsDiff(HandEuler(convention, recovered), rotation);
    EXPECT_LE(error, bound) << EulerConventionName(convention) << " middle " << middle_rad;
    EXPECT_LE(error, kGimbalLockMatrixTolerance);
    worst = std::max(worst, error);
  }
  return worst;
}

TEST(Euler, TaitBryanGimbalLock) {
  std::mt19937 rng(43);  // fixed seed
  // Offsets from +-90 degrees: exact, within 1e-12 (singular by the threshold), around the
  // threshold 1e-10, and just outside it (regular, where uncompensated formulas lose
  // ~1e-16/offset).
  const std::vector<double> offsets = {0.0,   1e-15,  -1e-15, 1e-12, -1e-12, 5e-11, -5e-11, 1e-10,
                                       2e-10, -3e-10, 1e-9,   -1e-9, 1e-8,   1e-6,  -1e-4};
  for (const EulerConvention convention :
       {EulerConvention::kFixedXYZ, EulerConvention::kIntrinsicZYX,
        EulerConvention::kIntrinsicXYZ}) {
    Worst worst_singular("gimbal_lock_matrix_error_" +
                         std::string(EulerConventionName(convention)));
    Worst worst_near("near_gimbal_lock_matrix_error_" +
                     std::string(EulerConventionName(convention)));
    for (const double sign : {1.0, -1.0}) {
      for (const double offset : offsets) {
        const double error =
            CheckNearSingular(convention, sign * kPi / 2 + offset, std::abs(offset) <= 1e-12, rng);
        if (std::abs(offset) < kEulerSingularTolerance) {
          worst_singular.Add(error);
        } else if (std::abs(offset) > 2.5 * kEulerSingularTolerance) {
          worst_near.Add(error);  // regular path, compensated: rounding error only
        }
      }
    }
    worst_singular.Report();
    worst_near.Report();
  }
}

TEST(Euler, ZyzSingularMiddleZeroAndPi) {
  std::mt19937 rng(47);  // fixed seed
  const std::vector<double> offsets = {0.0, 1e-15, 1e-12, 5e-11, 2e-10, 1e-9, 1e-8, 1e-6};
  Worst worst_singular("gimbal_lock_matrix_error_intrinsic_zyz");
  Worst worst_near("near_gimbal_lock_matrix_error_intrinsic_zyz");
  for (const double offset : offsets) {
    for (const double middle : {offset, kPi - offset, -offset, kPi + offset}) {
      const double error =
          CheckNearSingular(EulerConvention::kIntrinsicZYZ, middle, std::abs(offset) <= 1e-12, rng);
      if (offset < kEulerSingularTolerance) {
        worst_singular.Add(error);
      } else if (offset > 2.5 * kEulerSingularTolerance) {
        worst_near.Add(error);
      }
    }
  }
  worst_singular.Report();
  worst_near.Report();
}

TEST(Euler, Identity) {
  for (const EulerConvention convention : AllConventions()) {
    const Eigen::Vector3d angles = EulerFromMatrix(convention, Eigen::Matrix3d::Identity());
    // The identity is a regular point for Tait-Bryan (unique angles 0) and singular for ZYZ (last
    // angle 0 by the rule, so the first is 0 too). Exact: only atan2(0, 1) is involved.
    EXPECT_EQ(angles, Eigen::Vector3d::Zero()) << EulerConventionName(convention);
    EXPECT_EQ(MatrixFromEuler(convention, angles), Eigen::Matrix3d::Identity());
  }
}

TEST(Euler, OuterAnglesOfPiAreReportedAsPi) {
  // Half turns about the axes make atan2 see (+-0, -1); the range is (-pi, pi], never -pi.
  const std::vector<Eigen::Matrix3d> rotations = {
      HandRotX(kPi), HandRotY(kPi), HandRotZ(kPi),
      RotX(-kPi),    RotZ(-kPi),    Eigen::Vector3d(-1, -1, 1).asDiagonal()};
  for (const EulerConvention convention : AllConventions()) {
    for (const Eigen::Matrix3d& rotation : rotations) {
      const Eigen::Vector3d angles = EulerFromMatrix(convention, rotation);
      ExpectEulerRanges(convention, angles);
      EXPECT_LE(MaxAbsDiff(HandEuler(convention, angles), rotation), kRoundTripTolerance);
    }
  }
}

TEST(Euler, VendorFacts) {
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  // cos(pi/2) in double is 6e-17; two factors, so 1e-15.
  constexpr double kTol = 1e-15;
  // URDF rpy (0, 0, pi/2) maps x to y; rpy (pi/2, 0, 0) maps y to z; rpy (0, pi/2, 0) maps z to x.
  EXPECT_LE(MaxAbsDiff(MatrixFromEuler(EulerConvention::kFixedXYZ, {0, 0, kPi / 2}) * x, y), kTol);
  EXPECT_LE(MaxAbsDiff(MatrixFromEuler(EulerConvention::kFixedXYZ, {kPi / 2, 0, 0}) * y, z), kTol);
  EXPECT_LE(MaxAbsDiff(MatrixFromEuler(EulerConvention::kFixedXYZ, {0, kPi / 2, 0}) * z, x), kTol);
  // Fixed axes: roll first, then yaw about the fixed z. rpy (pi/2, 0, pi/2) maps x->y, y->z, z->x
  // (the other factor order would map x to z).
  const Eigen::Matrix3d rpy = MatrixFromEuler(EulerConvention::kFixedXYZ, {kPi / 2, 0, kPi / 2});
  EXPECT_LE(MaxAbsDiff(rpy * x, y), kTol);
  EXPECT_LE(MaxAbsDiff(rpy * y, z), kTol);
  EXPECT_LE(MaxAbsDiff(rpy * z, x), kTol);
  // KUKA A (about z) = 90 maps x to y; C (about x'') = 90 maps y to z.
  EXPECT_LE(MaxAbsDiff(MatrixFromEuler(EulerConvention::kIntrinsicZYX, {kPi / 2, 0, 0}) * x, y),
            kTol);
  EXPECT_LE(MaxAbsDiff(MatrixFromEuler(EulerConvention::kIntrinsicZYX, {0, 0, kPi / 2}) * y, z),
            kTol);
  // Staubli Rx = 90, Rz = 90 (moving axes): x -> Rx(90) y = z.
  EXPECT_LE(
      MaxAbsDiff(MatrixFromEuler(EulerConvention::kIntrinsicXYZ, {kPi / 2, 0, kPi / 2}) * x, z),
      kTol);

  // kFixedXYZ (r, p, y) is kIntrinsicZYX (y, p, r).
  std::mt19937 rng(53);  // fixed seed
  std::uniform_real_distribution<double> angle_rad(-kPi, kPi);
  for (int i = 0; i < kSamples; ++i) {
    const double roll = angle_rad(rng), pitch = angle_rad(rng) / 2, yaw = angle_rad(rng);
    EXPECT_LE(MaxAbsDiff(MatrixFromEuler(EulerConvention::kFixedXYZ, {roll, pitch, yaw}),
                         MatrixFromEuler(EulerConvention::kIntrinsicZYX, {yaw, pitch, roll})),
              kRoundTripTolerance);
  }
}

TEST(Euler, ConventionNames) {
  EXPECT_EQ(EulerConventionName(EulerConvention::kFixedXYZ), "fixed_xyz");
  EXPECT_EQ(EulerConventionName(EulerConvention::kIntrinsicZYX), "intrinsic_zyx");
  EXPECT_EQ(EulerConventionName(EulerConvention::kIntrinsicXYZ), "intrinsic_xyz");
  EXPECT_EQ(EulerConventionName(EulerConvention::kIntrinsicZYZ), "intrinsic_zyz");
}

// ---- NearestRotation ---------------------------------------------------------------------------

TEST(NearestRotation, RecoversThePolarFactor) {
  std::mt19937 rng(59);  // fixed seed
  Worst worst("nearest_rotation_polar_factor");
  for (int i = 0; i < kSamples; ++i) {
    const Eigen::Matrix3d rotation = RandomUnitQuaternion(rng).Matrix();
    // M = R S with S symmetric positive definite: R is the nearest rotation (polar decomposition).
    const Eigen::Matrix3d e = RandomVector(rng, 1.0).asDiagonal();
    const Eigen::Matrix3d q = RandomUnitQuaternion(rng).Matrix();
    const Eigen::Matrix3d stretch =
        q * (Eigen::Matrix3d::Identity() + 0.1 * e) * q.transpose();  // eigenvalues in [0.9, 1.1]
    const double error = MaxAbsDiff(NearestRotation(rotation * stretch), rotation);
    EXPECT_LE(error, kRoundTripTolerance);  // SVD of a well-conditioned 3x3: a few ulp
    worst.Add(error);
  }
  worst.Report();
  // A reflection-like input gets the nearest proper rotation: max trace(R^T M) over SO(3) for
  // M = diag(1, 2, -3) is at diag(-1, 1, -1) (trace 4).
  const Eigen::Matrix3d m = Eigen::Vector3d(1, 2, -3).asDiagonal();
  const Eigen::Matrix3d expected = Eigen::Vector3d(-1, 1, -1).asDiagonal();
  EXPECT_LE(MaxAbsDiff(NearestRotation(m), expected), kRoundTripTolerance);
}

// ---- Rigid3 ------------------------------------------------------------------------------------

struct RandomTransform {
  Rigid3 rigid;
  Eigen::Matrix4d matrix;  // written out from the quaternion formula
};

RandomTransform MakeRandomTransform(std::mt19937& rng) {
  const UnitQuaternion u = RandomUnitQuaternion(rng);
  const Eigen::Vector3d translation_m = RandomVector(rng, 2.0);
  Eigen::Matrix4d matrix = Eigen::Matrix4d::Identity();
  matrix.topLeftCorner<3, 3>() = u.Matrix();
  matrix.topRightCorner<3, 1>() = translation_m;
  return {Rigid3(Eigen::Quaterniond(u.w, u.x, u.y, u.z), translation_m), matrix};
}

// Translations up to 2 m and products of two or three transforms: errors stay a few ulp of the
// largest entry (~1e-15 m), so kRoundTripTolerance applies in metres too.

TEST(Rigid3, CompositionMatchesMatrixProducts) {
  std::mt19937 rng(61);  // fixed seed
  Worst worst_compose("rigid_composition_vs_4x4_product");
  Worst worst_point("rigid_point_vs_4x4_product");
  for (int i = 0; i < kSamples; ++i) {
    const RandomTransform a_from_b = MakeRandomTransform(rng);
    const RandomTransform b_from_c = MakeRandomTransform(rng);
    const Rigid3 a_from_c = a_from_b.rigid * b_from_c.rigid;
    const Eigen::Matrix4d a_from_c_matrix = a_from_b.matrix * b_from_c.matrix;
    const double compose_error = MaxAbsDiff(a_from_c.ToMatrix(), a_from_c_matrix);
    EXPECT_LE(compose_error, kRoundTripTolerance);
    EXPECT_LE(MaxAbsDiff(a_from_c.ToMatrix3x4(), a_from_c_matrix.topRows<3>()),
              kRoundTripTolerance);
    worst_compose.Add(compose_error);

    const Eigen::Vector3d x_in_c = RandomVector(rng, 2.0);
    const Eigen::Vector3d x_in_a = a_from_c * x_in_c;
    const Eigen::Vector4d expected = a_from_c_matrix * x_in_c.homogeneous();
    const double point_error =
        std::max(MaxAbsDiff(x_in_a, expected.head<3>()),
                 MaxAbsDiff(a_from_b.rigid * (b_from_c.rigid * x_in_c), expected.head<3>()));
    EXPECT_LE(point_error, kRoundTripTolerance);
    worst_point.Add(point_error);
  }
  worst_compose.Report();
  worst_point.Report();
}

TEST(Rigid3, InverseComposesToIdentity) {
  std::mt19937 rng(67);  // fixed seed
  Worst worst("rigid_inverse");
  for (int i = 0; i < kSamples; ++i) {
    const RandomTransform a_from_b = MakeRandomTransform(rng);
    const Rigid3 b_from_a = a_from_b.rigid.Inverse();
    const double error = std::max(
        {MaxAbsDiff((b_from_a * a_from_b.rigid).ToMatrix(), Eigen::Matrix4d::Identity()),
         MaxAbsDiff((a_from_b.rigid * b_from_a).ToMatrix(), Eigen::Matrix4d::Identity()),
         MaxAbsDiff(b_from_a.ToMatrix(), a_from_b.matrix.inverse())});  // Eigen's general inverse
    EXPECT_LE(error, kRoundTripTolerance);
    worst.Add(error);
  }
  worst.Report();
  EXPECT_EQ(Rigid3::Identity().ToMatrix(), Eigen::Matrix4d::Identity());
  EXPECT_EQ(Rigid3::Identity() * Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(1, 2, 3));
}

TEST(Rigid3, ConstructorsAndFromMatrix) {
  std::mt19937 rng(71);  // fixed seed
  std::uniform_real_distribution<double> perturbation(-1e-9, 1e-9);
  Worst worst_round_trip("rigid_from_matrix_round_trip");
  Worst worst_nearest("rigid_from_matrix_nearest_rotation");
  for (int i = 0; i < kSamples; ++i) {
    const RandomTransform t = MakeRandomTransform(rng);
    const Eigen::Matrix3d rotation = t.matrix.topLeftCorner<3, 3>();
    const Eigen::Vector3d translation_m = t.matrix.topRightCorner<3, 1>();
    const double round_trip =
        std::max(MaxAbsDiff(Rigid3::FromMatrix(t.matrix).ToMatrix(), t.matrix),
                 MaxAbsDiff(Rigid3(rotation, translation_m).ToMatrix(), t.matrix));
    EXPECT_LE(round_trip, kRoundTripTolerance);
    worst_round_trip.Add(round_trip);

    // FromMatrix re-orthonormalises: a 1e-9 perturbation of the rotation block comes back as a
    // rotation to rounding error, within the perturbation's size (~1e-9, here 1e-8) of the
    // original.
    Eigen::Matrix4d perturbed = t.matrix;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        perturbed(r, c) += perturbation(rng);
      }
    }
    const Rigid3 repaired = Rigid3::FromMatrix(perturbed);
    EXPECT_EQ(CheckRotation(repaired.RotationMatrix(), 1e-14), std::nullopt);
    EXPECT_LE(MaxAbsDiff(repaired.RotationMatrix(), rotation), 1e-8);
    EXPECT_EQ(repaired.translation, translation_m);

    // ... and it is the nearest rotation: for M = R S with S symmetric positive definite (here
    // |S - I| ~ 1e-7, so CheckRigid accepts M) the result is R, to rounding. A plain
    // quaternion-from-matrix would be off by ~1e-7.
    const Eigen::Matrix3d q = RandomUnitQuaternion(rng).Matrix();
    const Eigen::Matrix3d stretch = q *
                                    (Eigen::Matrix3d::Identity() +
                                     1e-7 * Eigen::Matrix3d(RandomVector(rng, 1.0).asDiagonal())) *
                                    q.transpose();
    Eigen::Matrix4d stretched = t.matrix;
    stretched.topLeftCorner<3, 3>() = rotation * stretch;
    ASSERT_EQ(CheckRigid(stretched), std::nullopt);
    const double nearest_error =
        MaxAbsDiff(Rigid3::FromMatrix(stretched).RotationMatrix(), rotation);
    EXPECT_LE(nearest_error, kRoundTripTolerance);
    worst_nearest.Add(nearest_error);
  }
  worst_round_trip.Report();
  worst_nearest.Report();

  // The quaternion constructor normalises.
  const Rigid3 scaled(Eigen::Quaterniond(2.0, 0.0, 0.0, 2.0), Eigen::Vector3d::Zero());
  EXPECT_NEAR(scaled.rotation.norm(), 1.0, 1e-15);
  EXPECT_LE(MaxAbsDiff(scaled.RotationMatrix(), HandRotZ(kPi / 2)), 1e-15);
}

// ---- CheckRigid / CheckRotation ----------------------------------------------------------------

TEST(CheckRigid, AcceptsRigidTransformsAndTinyPerturbations) {
  EXPECT_EQ(CheckRigid(Eigen::Matrix4d::Identity()), std::nullopt);
  EXPECT_EQ(CheckRotation(Eigen::Matrix3d::Identity()), std::nullopt);
  std::mt19937 rng(73);  // fixed seed
  std::uniform_real_distribution<double> perturbation(-1e-9, 1e-9);
  for (int i = 0; i < 1000; ++i) {
    Eigen::Matrix4d matrix = MakeRandomTransform(rng).matrix;
    EXPECT_EQ(CheckRigid(matrix), std::nullopt);
    // 1e-9 per entry moves R^T R by ~6e-9, far below the 1e-6 contract tolerance.
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) {
        matrix(r, c) += perturbation(rng);
      }
    }
    EXPECT_EQ(CheckRigid(matrix), std::nullopt);
    EXPECT_EQ(CheckRotation(matrix.topLeftCorner<3, 3>()), std::nullopt);
  }
}

TEST(CheckRigid, RejectsNonFiniteEntriesFirst) {
  Eigen::Matrix4d matrix = Eigen::Matrix4d::Identity();
  matrix(1, 2) = std::numeric_limits<double>::quiet_NaN();
  matrix(3, 0) = 5.0;  // also a bad last row: the non-finite entry is reported first
  EXPECT_EQ(CheckRigid(matrix), "entry (1,2) is not finite: nan");

  // NaN compares false: without the finiteness check first, a NaN rotation would pass.
  Eigen::Matrix3d nan_rotation = Eigen::Matrix3d::Identity();
  nan_rotation(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(CheckRotation(nan_rotation), "entry (0,0) is not finite: nan");

  Eigen::Matrix4d inf_translation = Eigen::Matrix4d::Identity();
  inf_translation(0, 3) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(CheckRigid(inf_translation), "entry (0,3) is not finite: inf");
  Eigen::Matrix4d inf_last_row = Eigen::Matrix4d::Identity();
  inf_last_row(3, 3) = -std::numeric_limits<double>::infinity();
  EXPECT_EQ(CheckRigid(inf_last_row), "entry (3,3) is not finite: -inf");
}

TEST(CheckRigid, RejectsScaleShearAndReflectionWithMeasuredValues) {
  std::mt19937 rng(79);  // fixed seed
  const Eigen::Matrix3d rotation = RandomUnitQuaternion(rng).Matrix();
  Eigen::Matrix4d matrix = Eigen::Matrix4d::Identity();

  // Scaled by 1.001: R^T R - I = (1.001^2 - 1) I = 2.001e-3 I.
  matrix.topLeftCorner<3, 3>() = 1.001 * rotation;
  EXPECT_EQ(CheckRigid(matrix), "rotation is not orthonormal: max |R^T R - I| = 2.0e-03 > 1e-06");
  EXPECT_EQ(CheckRotation(1.001 * rotation),
            "rotation is not orthonormal: max |R^T R - I| = 2.0e-03 > 1e-06");

  // Shear x += 0.01 y: R^T R - I has 0.01 off the diagonal.
  Eigen::Matrix3d shear = Eigen::Matrix3d::Identity();
  shear(0, 1) = 0.01;
  matrix.topLeftCorner<3, 3>() = rotation * shear;
  EXPECT_EQ(CheckRigid(matrix), "rotation is not orthonormal: max |R^T R - I| = 1.0e-02 > 1e-06");

  // Reflection: orthonormal with determinant -1.
  matrix.topLeftCorner<3, 3>() = rotation * Eigen::Vector3d(1, 1, -1).asDiagonal();
  EXPECT_EQ(CheckRigid(matrix), "determinant is -1 (a reflection, not a rotation)");
  EXPECT_EQ(CheckRotation(-rotation), "determinant is -1 (a reflection, not a rotation)");

  // Scaled by 1 + 4e-7: orthonormal within 1e-6 (8e-7) but the determinant is 1 + 1.2e-6.
  const std::optional<std::string> slightly_scaled = CheckRotation((1 + 4e-7) * rotation);
  ASSERT_TRUE(slightly_scaled.has_value());
  EXPECT_EQ(slightly_scaled->rfind("determinant is 1.0000012", 0), 0u) << *slightly_scaled;

  // The tolerance argument is used: 1e-5 off fails at 1e-6 and passes at 1e-4.
  Eigen::Matrix3d off = rotation;
  off(0, 0) += 1e-5;
  EXPECT_NE(CheckRotation(off), std::nullopt);
  EXPECT_EQ(CheckRotation(off, 1e-4), std::nullopt);
}

TEST(CheckRigid, RejectsWrongLastRow) {
  Eigen::Matrix4d matrix = Eigen::Matrix4d::Identity();
  matrix(3, 2) = 0.1;
  EXPECT_EQ(CheckRigid(matrix),
            "last row is not 0 0 0 1: it is 0 0 0.1 1 (max deviation 1.0e-01 > 1e-06)");
  matrix(3, 2) = 0.0;
  matrix(3, 3) = 1.000002;  // visible in the message even though it rounds to 1 at 6 digits
  const std::optional<std::string> reason = CheckRigid(matrix);
  ASSERT_TRUE(reason.has_value());
  EXPECT_NE(reason->find("it is 0 0 0 1.000002 "), std::string::npos) << *reason;
  matrix(3, 3) = 0.0;  // a projective matrix
  EXPECT_NE(CheckRigid(matrix), std::nullopt);
}

// ---- RotationAngleBetween ----------------------------------------------------------------------

TEST(RotationAngleBetween, MatchesAcosOfTrace) {
  std::mt19937 rng(83);  // fixed seed
  Worst worst("rotation_angle_between_vs_acos");
  for (int i = 0; i < kSamples; ++i) {
    const UnitQuaternion ua = RandomUnitQuaternion(rng);
    const UnitQuaternion ub = RandomUnitQuaternion(rng);
    const Eigen::Quaterniond a(ua.w, ua.x, ua.y, ua.z);
    const Eigen::Quaterniond b(ub.w, ub.x, ub.y, ub.z);
    const double angle = RotationAngleBetween(a, b);
    EXPECT_GE(angle, 0.0);
    EXPECT_LE(angle, kPi);
    const double cos_angle =
        std::clamp(((ua.Matrix().transpose() * ub.Matrix()).trace() - 1.0) / 2.0, -1.0, 1.0);
    // acos amplifies the ~1e-15 error of the trace by 1/sin(angle): compare where sin > 1e-3,
    // with 1e-11 (~1e-15 / 1e-3 with margin).
    if (std::sqrt(1.0 - cos_angle * cos_angle) > 1e-3) {
      const double error = std::abs(angle - std::acos(cos_angle));
      EXPECT_LE(error, 1e-11);
      worst.Add(error);
    }
    // Symmetric, and independent of the sign and norm of either quaternion.
    EXPECT_NEAR(RotationAngleBetween(b, a), angle, 1e-15);
    const Eigen::Quaterniond minus_two_a(-2 * ua.w, -2 * ua.x, -2 * ua.y, -2 * ua.z);
    EXPECT_NEAR(RotationAngleBetween(minus_two_a, b), angle, 1e-14);
  }
  worst.Report();
}

TEST(RotationAngleBetween, AccurateNearZeroAndPi) {
  std::mt19937 rng(89);  // fixed seed
  for (const double angle : {0.0, 1e-12, 1e-8, 0.5, kPi - 1e-8, kPi - 1e-12, kPi}) {
    const Eigen::Quaterniond a(RandomUnitQuaternion(rng).Matrix());
    const Eigen::Quaterniond b =
        a * Eigen::Quaterniond(Eigen::AngleAxisd(angle, RandomUnitVector(rng)));
    // atan2 keeps relative precision near 0 and absolute near pi; acos would give ~1e-8 near 0.
    EXPECT_NEAR(RotationAngleBetween(a, b), angle, 1e-15 + 1e-14 * angle) << angle;
  }
  const Eigen::Quaterniond q(0.5, 0.5, 0.5, 0.5);
  const Eigen::Quaterniond minus_q(-0.5, -0.5, -0.5, -0.5);
  EXPECT_EQ(RotationAngleBetween(q, minus_q), 0.0);
}

}  // namespace
}  // namespace toolframe
