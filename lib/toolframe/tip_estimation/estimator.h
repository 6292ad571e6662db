// Paper 2's maximum-likelihood 3D tip (sec. III-B, eqs. 1-2): the tip's constant position in the
// hand frame that best explains noisy 2D detections in many views, under a mixture of a circular
// Gaussian around the tip's projection and a broad Gaussian of false detections, with the prior
// of the paper (uniform within a radius of the hand, near zero inside the robot's body).
// Eigen and core only in this header: Ceres stays in estimator.cpp (docs/tip-estimation.md).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "toolframe/camera/pinhole.h"
#include "toolframe/core/rigid3.h"

namespace toolframe::tip_estimation {

// One 2D detection of the tip in one frame and the kinematics of that frame.
struct Observation {
  Eigen::Vector2d detection_px = Eigen::Vector2d::Zero();  // in the (distorted) image
  Rigid3 camera_from_hand;
};

// The robot's body, where the tip cannot be, as simple shapes in the hand frame.
struct Sphere {
  Eigen::Vector3d centre_m = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
};
struct Box {  // axis-aligned in the hand frame
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_m = Eigen::Vector3d::Zero();
};
struct Prior {
  double max_distance_m = 1.0;  // uniform within this of the hand's origin
  std::vector<Sphere> body_spheres;
  std::vector<Box> body_boxes;
  // The "approximately zero" probability outside the support, as a log-density penalty per metre
  // of violation (a smooth wall the optimisers can descend).
  double wall_per_m = 1e4;
};

// kCeres: Ceres' Levenberg-Marquardt on one residual block per detection with the mixture as a
// per-detection robust loss (the default, docs/tip-estimation.md says why). kNelderMead: the
// derivative-free reference (nelder_mead.h) on NegativeLogPosterior. kCeresLbfgs: Ceres'
// GradientProblem with L-BFGS on the same objective (measured against kCeres, kept for comparison).
enum class Solver { kCeres, kNelderMead, kCeresLbfgs };

struct EstimateOptions {
  // Mixture parameters of eq. (1). Unset sigma_t and m are estimated by EM; unset sigma_f is the
  // image's half diagonal (the spread of a uniform false detection), or by EM with
  // estimate_sigma_f.
  std::optional<double> sigma_t_px;  // the detection noise of true detections
  std::optional<double> sigma_f_px;  // the false detections' broad Gaussian, centred on the image
  // Unset sigma_f_px: EM estimates it too (started at the half diagonal) when this is true; false
  // (the default) keeps the half diagonal. Measured on motion-tip's fresh set with 30 % random
  // false detections, EM's sigma_f let two wrong grasps through (24 and 127 mm off) that the fixed
  // half diagonal refuses (docs/tip-estimation.md).
  bool estimate_sigma_f = false;
  std::optional<double> mixing;  // m: the share of false detections
  Prior prior;
  Solver solver = Solver::kCeres;
  int max_em_iterations = 30;
  // EM's ceiling on sigma_t (px): EM reaching it refuses the estimate. On false detections alone
  // chance clusters of rays are fitted with sigma_t of 15-40 px; on motion-tip's grasps whose
  // detections split between two features (a hammer's face and peen) with 7.6-9.9 px, while every
  // grasp estimated within 5 mm had at most 6.8 px (docs/tip-estimation.md).
  double max_sigma_t_px = 7.2;
  // Refusals: fewer detections than this, or views that do not differ enough.
  int min_observations = 6;
  // The hand's orientation relative to the camera must span at least this (the largest angle
  // between two frames' camera_from_hand rotations): without rotation the tip's depth along the
  // ray is not observable.
  double min_rotation_spread_deg = 10.0;
};

struct Estimate {
  bool usable = false;
  std::string reason;  // why not usable ("" when usable)
  Eigen::Vector3d tip_in_hand_m = Eigen::Vector3d::Zero();
  // Of tip_in_hand_m, m^2: the inverse of the negative log-likelihood's Hessian at the optimum
  // (Gauss-Newton with the final responsibilities).
  Eigen::Matrix3d covariance_m2 = Eigen::Matrix3d::Zero();
  double sigma_t_px = 0.0, sigma_f_px = 0.0, mixing = 0.0;  // those used at the optimum
  double log_likelihood = 0.0;                              // eq. (2)'s objective at the optimum
  std::vector<double> inlier_probability;                   // per observation, the responsibility
  int inliers = 0;                        // observations with inlier probability > 0.5
  double rms_inlier_reprojection_px = 0;  // of those
  double rotation_spread_deg = 0;         // as in EstimateOptions::min_rotation_spread_deg
  int em_iterations = 0;
  int solver_iterations = 0;  // summed over EM steps and starts
};

// Eq. (2). Precondition: camera.Check() has no complaint. Starts: a linear initialisation from the
// back-projected rays (the point closest to all rays, in the hand frame) and a few spread points,
// best kept. Never throws on bad data: returns usable = false with the reason.
Estimate EstimateTip(const camera::PinholeCamera& camera,
                     const std::vector<Observation>& observations,
                     const EstimateOptions& options = {});

// Paper 2's tip is the tool's point farthest from the hand. After EstimateTip, the detections it
// calls false (inlier probability < 0.5) are estimated on their own when they are at least
// `min_share` of all and at least min_observations. When they agree on a point (a usable
// estimate) farther from the hand's origin by more than `min_farther_m`, that point is the tip:
// the first was a feature that moves with the hand, nearer to it (a drill's chuck, on which the
// detector recurs). The returned estimate's inlier_probability covers all observations (0 for
// those of the other point); `other`, if given, receives the estimate not chosen (usable = false
// when there was none).
struct DistalOptions {
  double min_share = 0.2;
  double min_farther_m = 0.01;
};
Estimate EstimateDistalTip(const camera::PinholeCamera& camera,
                           const std::vector<Observation>& observations,
                           const EstimateOptions& options, const DistalOptions& distal,
                           Estimate* other = nullptr);

// The negative of eq. (2)'s objective at `tip_in_hand_m` with fixed mixture parameters (for tests
// and the comparison against SciPy's Nelder-Mead).
double NegativeLogPosterior(const camera::PinholeCamera& camera,
                            const std::vector<Observation>& observations,
                            const Eigen::Vector3d& tip_in_hand_m, double sigma_t_px,
                            double sigma_f_px, double mixing, const Prior& prior);

// The pixel of a point in the camera frame, by the templated projection the Ceres residuals use
// (the arithmetic of camera::PinholeCamera::Project), and with `jacobian` its derivative
// d pixel / d point (px per m) by automatic differentiation. Precondition x_in_camera.z() > 0.
Eigen::Vector2d ProjectWithJacobian(const camera::PinholeCamera& camera,
                                    const Eigen::Vector3d& x_in_camera,
                                    Eigen::Matrix<double, 2, 3>* jacobian = nullptr);

}  // namespace toolframe::tip_estimation
