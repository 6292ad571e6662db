#include "toolframe/pivot/pivot.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>

#include "toolframe/core/numbers.h"
#include "toolframe/core/rotation.h"

namespace toolframe::pivot {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();
// Above this condition number the system is rank deficient in double precision (1 / sqrt(eps):
// the smallest eigenvalue of A^T A / n, sin^2(spread), is then at the rounding level).
constexpr double kRankDeficientCondition = 6.7e7;
// A RANSAC sample whose own spread has sin^2 below this (spread < 0.06 deg) is degenerate (e.g.
// two poses with the same orientation): it is skipped instead of fitted.
constexpr double kDegenerateSampleSin2 = 1e-6;

struct Pose {
  Eigen::Matrix3d rotation;  // base_from_hand rotation
  Eigen::Vector3d translation_m;
};

// Uniform integer in [0, n) from the raw 64-bit output (the standard specifies mt19937_64's
// output, not uniform_int_distribution's algorithm, so this keeps results equal across standard
// libraries). Rejection of the 2^64 mod n lowest values makes it exactly uniform.
std::size_t UniformIndex(std::mt19937_64& rng, std::size_t n) {
  assert(n > 0);
  const std::uint64_t bound = n;
  const std::uint64_t reject_below = (0 - bound) % bound;  // 2^64 mod n
  std::uint64_t x = rng();
  while (x < reject_below) x = rng();
  return static_cast<std::size_t>(x % bound);
}

std::string AxisText(const Eigen::Vector3d& axis) {
  return "(" + FormatFixed(axis.x(), 2) + ", " + FormatFixed(axis.y(), 2) + ", " +
         FormatFixed(axis.z(), 2) + ")";
}

// Least squares over `indices` after eliminating the pivot by centring:
//   sum_i |(R_i - Rbar) tip + (t_i - tbar)|^2 -> min,   pivot = Rbar tip + tbar,
// which has the same minimiser as the 3n x 6 system. The 3m x 3 system is solved by Householder
// QR with column pivoting. Returns false when the system is rank deficient.
bool SolveSubset(const std::vector<Pose>& poses, const std::vector<std::size_t>& indices,
                 Eigen::Vector3d* tip_in_hand_m, Eigen::Vector3d* pivot_in_base_m) {
  const auto m = static_cast<Eigen::Index>(indices.size());
  if (m < static_cast<Eigen::Index>(kMinimalSetSize)) return false;
  Eigen::Matrix3d mean_rotation = Eigen::Matrix3d::Zero();
  Eigen::Vector3d mean_translation = Eigen::Vector3d::Zero();
  for (std::size_t i : indices) {
    mean_rotation += poses[i].rotation;
    mean_translation += poses[i].translation_m;
  }
  mean_rotation /= static_cast<double>(m);
  mean_translation /= static_cast<double>(m);
  Eigen::MatrixXd centred(3 * m, 3);
  Eigen::VectorXd rhs(3 * m);
  for (Eigen::Index k = 0; k < m; ++k) {
    const Pose& pose = poses[indices[static_cast<std::size_t>(k)]];
    centred.middleRows<3>(3 * k) = pose.rotation - mean_rotation;
    rhs.segment<3>(3 * k) = mean_translation - pose.translation_m;
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(centred);
  // Rank threshold relative to the largest pivot: a centred block is at most 2 in norm, and
  // sin(spread) below ~1e-8 is the rounding level (kRankDeficientCondition).
  qr.setThreshold(1e-10);
  if (qr.rank() < 3) return false;
  *tip_in_hand_m = qr.solve(rhs);
  *pivot_in_base_m = mean_rotation * *tip_in_hand_m + mean_translation;
  return tip_in_hand_m->allFinite() && pivot_in_base_m->allFinite();
}

// The minimal set: 3 poses, fixed-size. Returns false for a degenerate sample.
bool SolveMinimal(const std::vector<Pose>& poses, const std::size_t (&sample)[kMinimalSetSize],
                  Eigen::Vector3d* tip_in_hand_m, Eigen::Vector3d* pivot_in_base_m) {
  Eigen::Matrix3d mean_rotation = Eigen::Matrix3d::Zero();
  Eigen::Vector3d mean_translation = Eigen::Vector3d::Zero();
  for (std::size_t i : sample) {
    mean_rotation += poses[i].rotation;
    mean_translation += poses[i].translation_m;
  }
  mean_rotation /= 3.0;
  mean_translation /= 3.0;
  Eigen::Matrix<double, 9, 3> centred;
  Eigen::Matrix<double, 9, 1> rhs;
  for (Eigen::Index k = 0; k < 3; ++k) {
    const Pose& pose = poses[sample[static_cast<std::size_t>(k)]];
    centred.middleRows<3>(3 * k) = pose.rotation - mean_rotation;
    rhs.segment<3>(3 * k) = mean_translation - pose.translation_m;
  }
  // sin^2 of the sample's own spread: the smallest eigenvalue of C^T C / 3 (see
  // ComputeOrientationSpread).
  const Eigen::Matrix3d normal = centred.transpose() * centred / 3.0;
  const double min_eigenvalue =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(normal, Eigen::EigenvaluesOnly)
          .eigenvalues()(0);
  if (!(min_eigenvalue >= kDegenerateSampleSin2)) return false;
  *tip_in_hand_m = centred.colPivHouseholderQr().solve(rhs);
  *pivot_in_base_m = mean_rotation * *tip_in_hand_m + mean_translation;
  return true;
}

double Residual(const Pose& pose, const Eigen::Vector3d& tip_in_hand_m,
                const Eigen::Vector3d& pivot_in_base_m) {
  return (pose.rotation * tip_in_hand_m + pose.translation_m - pivot_in_base_m).norm();
}

// P(|x| <= r) for x ~ N(0, I_3): the chi distribution with 3 degrees of freedom.
double Chi3Cdf(double r) {
  return std::erf(r / std::numbers::sqrt2) -
         std::sqrt(2.0 / std::numbers::pi) * r * std::exp(-0.5 * r * r);
}

// The r with Chi3Cdf(r) = p, by bisection (the CDF is increasing), for p in (0, 1).
double Chi3Quantile(double p) {
  double low = 0.0;
  double high = 40.0;  // Chi3Cdf(40) = 1 in double precision
  for (int i = 0; i < 200 && high - low > 1e-14; ++i) {
    const double mid = 0.5 * (low + high);
    (Chi3Cdf(mid) < p ? low : high) = mid;
  }
  return 0.5 * (low + high);
}

// Draws of minimal sets needed so that, when a fraction `inlier_fraction` of the poses are
// inliers, at least one all-inlier set is drawn with probability `confidence`.
int RequiredDraws(double inlier_fraction, double confidence, int max_draws) {
  const double all_inlier = std::pow(std::clamp(inlier_fraction, 0.0, 1.0), 3.0);
  if (all_inlier >= 1.0) return 1;
  if (all_inlier <= 0.0) return max_draws;
  const double draws = std::ceil(std::log(1.0 - confidence) / std::log(1.0 - all_inlier));
  return static_cast<int>(std::clamp(draws, 1.0, static_cast<double>(max_draws)));
}

// Refuses `spread` against the options. `what` is "orientations" or "inlier orientations".
void CheckSpread(const OrientationSpread& spread, const PivotOptions& options,
                 const std::string& what) {
  if (spread.spread_deg < options.min_orientation_spread_deg) {
    std::string message = what + " span only " + FormatFixed(spread.spread_deg, 1) + " deg (< " +
                          FormatFixed(options.min_orientation_spread_deg, 1) +
                          " deg, spread of the least-tilted hand axis " +
                          AxisText(spread.least_tilted_axis_in_hand) + "): ";
    if (spread.max_angle_from_mean_deg >= options.min_orientation_spread_deg) {
      message +=
          "the poses turn mostly about that one axis (up to " +
          FormatFixed(spread.max_angle_from_mean_deg, 1) +
          " deg), which leaves the tip along it unobservable: tilt that axis about the pivot";
    } else {
      message += "tilt the tool further about the pivot, in at least two directions";
    }
    throw PivotError(PivotFailure::kSpreadTooSmall, message);
  }
  if (!(spread.condition_number <= options.max_condition_number)) {
    if (!(spread.condition_number <= kRankDeficientCondition)) {
      throw PivotError(PivotFailure::kPoorlyConditioned,
                       "the system is rank deficient (" + what +
                           " leave the tip along the hand axis " +
                           AxisText(spread.least_tilted_axis_in_hand) +
                           " unobservable): tilt the tool about the pivot in two directions");
    }
    std::ostringstream number;
    number << std::setprecision(3) << spread.condition_number;
    throw PivotError(PivotFailure::kPoorlyConditioned,
                     "the system is poorly conditioned: condition number " + number.str() + " (> " +
                         FormatFixed(options.max_condition_number, 0) + ", " + what + " span " +
                         FormatFixed(spread.spread_deg, 2) +
                         " deg): tilt the tool further about the pivot");
  }
}

OrientationSpread SpreadOf(const std::vector<Pose>& poses,
                           const std::vector<std::size_t>& indices) {
  std::vector<Eigen::Matrix3d> rotations;
  rotations.reserve(indices.size());
  for (std::size_t i : indices) rotations.push_back(poses[i].rotation);
  return ComputeOrientationSpread(rotations);
}

}  // namespace

bool PivotOptions::Validate(std::string* why) const {
  auto fail = [why](const std::string& text) {
    if (why) *why = text;
    return false;
  };
  if (!(min_orientation_spread_deg >= 0.0 && min_orientation_spread_deg < 90.0)) {
    return fail("min_orientation_spread_deg must be in [0, 90) degrees");
  }
  if (!(max_condition_number >= 1.0)) return fail("max_condition_number must be >= 1");
  if (!(inlier_threshold_m >= 0.0 && std::isfinite(inlier_threshold_m))) {
    return fail("inlier_threshold_m must be >= 0 metres (0 = automatic)");
  }
  if (!(sigma_k >= 1.0 && sigma_k <= 6.0)) return fail("sigma_k must be in [1, 6]");
  if (!(min_sigma_m > 0.0 && std::isfinite(min_sigma_m))) {
    return fail("min_sigma_m must be > 0 metres");
  }
  if (!(min_inlier_fraction > 0.0 && min_inlier_fraction <= 1.0)) {
    return fail("min_inlier_fraction must be in (0, 1]");
  }
  if (ransac_max_iterations < 1) return fail("ransac_max_iterations must be >= 1");
  if (!(ransac_confidence > 0.0 && ransac_confidence < 1.0)) {
    return fail("ransac_confidence must be in (0, 1)");
  }
  if (max_refinement_iterations < 1) return fail("max_refinement_iterations must be >= 1");
  if (!(holdout_fraction >= 0.0 && holdout_fraction <= 0.5)) {
    return fail("holdout_fraction must be in [0, 0.5]");
  }
  return true;
}

double ChiRadius3(double k) {
  assert(k > 0.0);
  return Chi3Quantile(std::erf(k / std::numbers::sqrt2));
}

OrientationSpread ComputeOrientationSpread(const std::vector<Eigen::Matrix3d>& rotations) {
  assert(!rotations.empty());
  const double n = static_cast<double>(rotations.size());
  Eigen::Matrix3d mean_rotation = Eigen::Matrix3d::Zero();
  for (const Eigen::Matrix3d& r : rotations) mean_rotation += r;
  mean_rotation /= n;
  // I - Rbar^T Rbar = (1/n) sum (R_i - Rbar)^T (R_i - Rbar), summed from the centred blocks so
  // that a small spread is not lost to cancellation. Its eigenvalues are 1 - s_j^2 (s_j the
  // singular values of Rbar); the smallest is sin^2(spread).
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Matrix3d& r : rotations) {
    const Eigen::Matrix3d d = r - mean_rotation;
    scatter += d.transpose() * d;
  }
  scatter /= n;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter);
  const double sin2 = std::clamp(eigen.eigenvalues()(0), 0.0, 1.0);
  const double sin_spread = std::sqrt(sin2);
  const double cos_spread = std::sqrt(1.0 - sin2);

  OrientationSpread spread;
  spread.spread_deg = std::atan2(sin_spread, cos_spread) * kRadToDeg;
  // cot(spread / 2) = (1 + cos) / sin: the condition number of [R_i | -I] (A^T A / n has the
  // eigenvalues 1 +- s_j).
  spread.condition_number = sin_spread > 0.0 ? (1.0 + cos_spread) / sin_spread : kInf;
  spread.least_tilted_axis_in_hand = eigen.eigenvectors().col(0).normalized();
  const Eigen::Quaterniond chordal_mean(NearestRotation(mean_rotation));
  for (const Eigen::Matrix3d& r : rotations) {
    spread.max_angle_from_mean_deg =
        std::max(spread.max_angle_from_mean_deg,
                 RotationAngleBetween(chordal_mean, Eigen::Quaterniond(r)) * kRadToDeg);
  }
  return spread;
}

double PivotResidual(const Rigid3& base_from_hand, const Eigen::Vector3d& tip_in_hand_m,
                     const Eigen::Vector3d& pivot_in_base_m) {
  return (base_from_hand * tip_in_hand_m - pivot_in_base_m).norm();
}

bool SolvePivotLeastSquares(const std::vector<Rigid3>& base_from_hand, const std::vector<bool>& use,
                            Eigen::Vector3d* tip_in_hand_m, Eigen::Vector3d* pivot_in_base_m) {
  assert(use.empty() || use.size() == base_from_hand.size());
  std::vector<Pose> poses;
  std::vector<std::size_t> indices;
  for (std::size_t i = 0; i < base_from_hand.size(); ++i) {
    poses.push_back({base_from_hand[i].RotationMatrix(), base_from_hand[i].translation});
    if (use.empty() || use[i]) indices.push_back(i);
  }
  return SolveSubset(poses, indices, tip_in_hand_m, pivot_in_base_m);
}

PivotResult SolvePivot(const std::vector<Rigid3>& base_from_hand, const PivotOptions& options) {
  std::string why;
  if (!options.Validate(&why)) throw std::invalid_argument("PivotOptions: " + why);
  const std::size_t n = base_from_hand.size();

  // Poses as matrices; reject non-finite input first (a NaN would pass every comparison below).
  std::vector<Pose> poses(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Quaterniond& q = base_from_hand[i].rotation;
    const double norm = q.norm();
    poses[i] = {q.coeffs().allFinite() && norm > 0.0 ? Eigen::Matrix3d(q.normalized())
                                                     : Eigen::Matrix3d::Constant(kInf),
                base_from_hand[i].translation};
    if (!poses[i].rotation.allFinite() || !poses[i].translation_m.allFinite()) {
      throw PivotError(PivotFailure::kNonFinite,
                       "pose " + std::to_string(i) +
                           " (0-based) is not finite (NaN or infinite entries, or a zero "
                           "quaternion): fix or remove it");
    }
  }

  PivotResult result;
  result.residual_m.assign(n, 0.0);
  result.inlier.assign(n, false);
  result.held_out.assign(n, false);
  std::mt19937_64 rng(options.seed);

  // Held-out poses: a seeded random subset (partial Fisher-Yates).
  const auto num_held_out =
      static_cast<std::size_t>(std::llround(options.holdout_fraction * static_cast<double>(n)));
  if (num_held_out > 0) {
    std::vector<std::size_t> order(n);
    for (std::size_t i = 0; i < n; ++i) order[i] = i;
    for (std::size_t k = 0; k < num_held_out; ++k) {
      std::swap(order[k], order[k + UniformIndex(rng, n - k)]);
      result.held_out[order[k]] = true;
    }
  }
  std::vector<std::size_t> fit;
  for (std::size_t i = 0; i < n; ++i) {
    if (!result.held_out[i]) fit.push_back(i);
  }
  result.num_fit_poses = fit.size();
  result.num_held_out = num_held_out;
  if (fit.size() < kMinPoses) {
    std::string message = "only " + std::to_string(fit.size()) + " poses to fit";
    if (num_held_out > 0) message += " (" + std::to_string(num_held_out) + " held out)";
    throw PivotError(PivotFailure::kTooFewPoses,
                     message + " (need at least " + std::to_string(kMinPoses) +
                         "): record more poses with the tip on the pivot");
  }
  CheckSpread(SpreadOf(poses, fit), options, "orientations");

  const double chi_radius = ChiRadius3(options.sigma_k);
  const bool automatic = options.inlier_threshold_m == 0.0;
  auto threshold_for = [&](double sigma_m) {
    return automatic ? chi_radius * std::max(sigma_m, options.min_sigma_m)
                     : options.inlier_threshold_m;
  };

  // Initial inlier set: all poses, or the consensus of the best RANSAC hypothesis.
  std::vector<std::size_t> inliers = fit;
  std::vector<double> residuals(n, 0.0);
  if (options.robust) {
    // Automatic threshold: LMedS (least median of residuals) over the minimal sets, sigma from the
    // median (median of chi_3 is 1.5382). Explicit threshold: MSAC (sum of min(r^2, T^2)).
    const double chi_median = Chi3Quantile(0.5);
    const std::size_t m = fit.size();
    std::vector<double> scratch(m);
    double best_cost = kInf;
    Eigen::Vector3d best_tip = Eigen::Vector3d::Zero();
    Eigen::Vector3d best_pivot = Eigen::Vector3d::Zero();
    double best_sigma_m = 0.0;
    int draws = RequiredDraws(options.min_inlier_fraction, options.ransac_confidence,
                              options.ransac_max_iterations);
    int iteration = 0;
    for (; iteration < draws; ++iteration) {
      std::size_t sample[kMinimalSetSize];
      sample[0] = fit[UniformIndex(rng, m)];
      do sample[1] = fit[UniformIndex(rng, m)];
      while (sample[1] == sample[0]);
      do sample[2] = fit[UniformIndex(rng, m)];
      while (sample[2] == sample[0] || sample[2] == sample[1]);
      Eigen::Vector3d tip;
      Eigen::Vector3d pivot;
      if (!SolveMinimal(poses, sample, &tip, &pivot)) continue;
      double cost = 0.0;
      std::size_t consensus = 0;
      if (automatic) {
        for (std::size_t k = 0; k < m; ++k) scratch[k] = Residual(poses[fit[k]], tip, pivot);
        const auto middle = scratch.begin() + static_cast<std::ptrdiff_t>((m - 1) / 2);
        std::nth_element(scratch.begin(), middle, scratch.end());
        cost = *middle;
      } else {
        const double t2 = options.inlier_threshold_m * options.inlier_threshold_m;
        for (std::size_t k = 0; k < m; ++k) {
          const double r = Residual(poses[fit[k]], tip, pivot);
          cost += std::min(r * r, t2);
          if (r * r <= t2) ++consensus;
        }
      }
      if (cost < best_cost) {
        best_cost = cost;
        best_tip = tip;
        best_pivot = pivot;
        best_sigma_m = automatic ? cost / chi_median : 0.0;
        if (!automatic) {
          // Adaptive stop for a known threshold: the consensus is a true inlier-fraction estimate.
          const double fraction = static_cast<double>(consensus) / static_cast<double>(m);
          draws = std::min(draws, RequiredDraws(fraction, options.ransac_confidence,
                                                options.ransac_max_iterations));
        }
      }
    }
    result.ransac_iterations = iteration;
    if (best_cost < kInf) {
      const double threshold = threshold_for(best_sigma_m);
      inliers.clear();
      for (std::size_t i : fit) {
        if (Residual(poses[i], best_tip, best_pivot) <= threshold) inliers.push_back(i);
      }
    }
    // No usable minimal set at all (every sample degenerate): start from all poses.
    if (inliers.size() < kMinimalSetSize) inliers = fit;
  }

  // Iterated k-sigma refinement: fit the inliers, estimate sigma from their residuals, re-classify
  // every fitted pose, until the set no longer changes.
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
  double sigma_m = 0.0;
  double threshold = kInf;
  for (int round = 1;; ++round) {
    if (!SolveSubset(poses, inliers, &tip, &pivot)) {
      CheckSpread(SpreadOf(poses, inliers), options, "inlier orientations");
      throw PivotError(PivotFailure::kPoorlyConditioned,
                       "the inlier system is rank deficient: tilt the tool about the pivot in two "
                       "directions");
    }
    double sum_squares = 0.0;
    for (std::size_t i : inliers) {
      const double r = Residual(poses[i], tip, pivot);
      sum_squares += r * r;
    }
    const double dof = 3.0 * static_cast<double>(inliers.size()) - 6.0;
    sigma_m = std::sqrt(sum_squares / dof);
    result.refinement_iterations = round;
    if (!options.robust) break;
    threshold = threshold_for(sigma_m);
    std::vector<std::size_t> next;
    for (std::size_t i : fit) {
      if (Residual(poses[i], tip, pivot) <= threshold) next.push_back(i);
    }
    if (next == inliers || next.size() < kMinimalSetSize ||
        round >= options.max_refinement_iterations) {
      break;
    }
    inliers = std::move(next);
  }

  // The final set: poses in `inliers` entered the fit that produced tip and pivot.
  for (std::size_t i = 0; i < n; ++i) residuals[i] = Residual(poses[i], tip, pivot);
  const std::size_t needed = std::max(
      kMinPoses, static_cast<std::size_t>(std::ceil(
                     options.min_inlier_fraction * static_cast<double>(fit.size()) - 1e-9)));
  if (inliers.size() < needed) {
    throw PivotError(PivotFailure::kTooFewInliers,
                     "only " + std::to_string(inliers.size()) + " of " +
                         std::to_string(fit.size()) + " poses agree within " +
                         FormatFixed(threshold * 1e3, 3) + " mm (need at least " +
                         std::to_string(needed) +
                         "): check that the tip stayed on the pivot and that all poses are of "
                         "one grasp");
  }
  result.spread = SpreadOf(poses, inliers);
  CheckSpread(result.spread, options, "inlier orientations");

  result.tip_in_hand_m = tip;
  result.pivot_in_base_m = pivot;
  result.sigma_m = sigma_m;
  result.inlier_threshold_m = threshold;
  result.residual_m = residuals;
  result.num_inliers = inliers.size();
  double sum = 0.0;
  double sum_squares = 0.0;
  Eigen::Matrix3d rotation_sum = Eigen::Matrix3d::Zero();
  for (std::size_t i : inliers) {
    result.inlier[i] = true;
    sum += residuals[i];
    sum_squares += residuals[i] * residuals[i];
    result.max_inlier_residual_m = std::max(result.max_inlier_residual_m, residuals[i]);
    rotation_sum += poses[i].rotation;
  }
  const double count = static_cast<double>(inliers.size());
  result.mean_spread_m = sum / count;
  result.rms_spread_m = std::sqrt(sum_squares / count);

  // sigma^2 (A^T A)^-1 with A^T A = [m I, -S^T; -S, m I], S = sum R_i (closed form of the 3m x 6
  // system [R_i | -I]); positive definite here since the condition check passed.
  Eigen::Matrix<double, 6, 6> normal;
  normal << count * Eigen::Matrix3d::Identity(), -rotation_sum.transpose(), -rotation_sum,
      count * Eigen::Matrix3d::Identity();
  const Eigen::Matrix<double, 6, 6> inverse =
      normal.ldlt().solve(Eigen::Matrix<double, 6, 6>::Identity());
  result.covariance_m2 = sigma_m * sigma_m * 0.5 * (inverse + inverse.transpose());
  result.tip_covariance_m2 = result.covariance_m2.topLeftCorner<3, 3>();
  result.pivot_covariance_m2 = result.covariance_m2.bottomRightCorner<3, 3>();

  if (num_held_out > 0) {
    double held_sum = 0.0;
    double held_squares = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!result.held_out[i] || !(residuals[i] <= threshold)) continue;
      ++result.num_held_out_inliers;
      held_sum += residuals[i];
      held_squares += residuals[i] * residuals[i];
    }
    if (result.num_held_out_inliers > 0) {
      const double held_count = static_cast<double>(result.num_held_out_inliers);
      result.held_out_mean_spread_m = held_sum / held_count;
      result.held_out_rms_spread_m = std::sqrt(held_squares / held_count);
    }
  }
  return result;
}

}  // namespace toolframe::pivot
