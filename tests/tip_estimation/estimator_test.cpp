// The maximum-likelihood tip of paper 2 (eqs. 1-2): the Jet projection against PinholeCamera,
// exact recovery without noise, accuracy against the Cramer-Rao bound, robustness to false
// detections (and that the mixture is what buys it), Ceres against Nelder-Mead, EM, the prior's
// walls, the covariance against the scatter of repeated trials, and the refusals. Every random
// number comes from a fixed-seed std::mt19937 (tests/tip_estimation/scene.h).
#include "toolframe/tip_estimation/estimator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>

#include "tip_estimation/scene.h"

namespace toolframe::tip_estimation {
namespace {

using testing::CramerRao;
using testing::MakeScene;
using testing::Scene;
using testing::SceneSpec;

EstimateOptions Fixed(double sigma_t, double mixing, Solver solver = Solver::kCeres) {
  EstimateOptions options;
  options.sigma_t_px = sigma_t;
  options.mixing = mixing;
  options.solver = solver;
  return options;
}

double Error(const Estimate& e, const Scene& s) {
  return (e.tip_in_hand_m - s.tip_in_hand_m).norm();
}

TEST(ProjectWithJacobian, MatchesPinholeCameraProjectWithEveryDistortionModel) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> lateral(-0.25, 0.25), depth(0.2, 1.0);
  const std::vector<std::vector<double>> models = {
      {},
      {-0.12, 0.05, 0.001, -0.0005, -0.01},
      {0.3, -0.1, 0.002, 0.001, 0.02, 0.25, -0.05, 0.01},
      {0.3, -0.1, 0.002, 0.001, 0.02, 0.25, -0.05, 0.01, 0.001, -0.002, 0.0015, 0.0005},
      {0.3, -0.1, 0.002, 0.001, 0.02, 0.25, -0.05, 0.01, 0.001, -0.002, 0.0015, 0.0005, 0.01,
       -0.02}};
  for (const std::vector<double>& d : models) {
    camera::PinholeCamera camera = testing::TestCamera(false);
    camera.distortion = d;
    for (int k = 0; k < 200; ++k) {
      const Eigen::Vector3d p(lateral(rng), lateral(rng), depth(rng));
      Eigen::Matrix<double, 2, 3> jacobian;
      const Eigen::Vector2d jet = ProjectWithJacobian(camera, p, &jacobian);
      // 1e-9 px: the same arithmetic in a different order at most (values ~ 1e3 px, so a few
      // ulps of 1e-13 each).
      EXPECT_LT((jet - camera.Project(p)).norm(), 1e-9) << "distortion size " << d.size();
      // The Jacobian against central differences (h = 1e-6 m: truncation ~ h^2 f''' ~ 1e-6 of
      // the entries ~ 1e3 px/m, rounding ~ 1e-13 / 1e-6; 1e-3 px/m bounds both).
      for (int c = 0; c < 3; ++c) {
        const double h = 1e-6;
        const Eigen::Vector3d step = h * Eigen::Vector3d::Unit(c);
        const Eigen::Vector2d numeric =
            (camera.Project(p + step) - camera.Project(p - step)) / (2 * h);
        EXPECT_LT((jacobian.col(c) - numeric).norm(), 1e-3) << "column " << c;
      }
    }
  }
}

TEST(EstimateTip, NoiseFreeDetectionsRecoverTheTipExactly) {
  SceneSpec spec;
  spec.noise_px = 0.0;
  const Scene scene = MakeScene(spec);
  ASSERT_TRUE(scene.all_visible);
  for (Solver solver : {Solver::kCeres, Solver::kNelderMead, Solver::kCeresLbfgs}) {
    const Estimate e = EstimateTip(scene.camera, scene.observations, Fixed(1.0, 0.05, solver));
    ASSERT_TRUE(e.usable) << e.reason;
    // 1e-6 m: the truth is the exact optimum (every residual zero); what is left is the solvers'
    // stopping tolerances (1e-10 m for Nelder-Mead's simplex, 1e-12 relative for Ceres).
    EXPECT_LT(Error(e, scene), 1e-6) << static_cast<int>(solver);
    EXPECT_EQ(e.inliers, spec.views);
  }
}

TEST(EstimateTip, TwoPixelNoiseIsWithinTheCramerRaoBound) {
  SceneSpec spec;
  spec.views = 60;
  spec.noise_px = 2.0;
  const Scene scene = MakeScene(spec);
  ASSERT_TRUE(scene.all_visible);
  const Eigen::Matrix3d crlb = CramerRao(scene, spec.noise_px);
  const double crlb_rms = std::sqrt(crlb.trace());
  // Lateral: 2 px at ~0.33 m depth over f = 550 px is 1.2 mm per view, / sqrt(60) = 0.16 mm; the
  // depth along the mean ray is worse by the views' angular spread (~1/sin(35 deg)), so the bound's
  // RMS is well under 1 mm: check it is, then the error against it.
  EXPECT_LT(crlb_rms, 1e-3);
  const Estimate e = EstimateTip(scene.camera, scene.observations, Fixed(2.0, 0.01));
  ASSERT_TRUE(e.usable) << e.reason;
  // |error|^2 / trace is below 25 with probability > 1 - 1e-5 for a 3D Gaussian at the bound
  // (Chebyshev-free: chi^2_3 tail), so 5 x the bound's RMS; 3 mm is "within a few mm".
  std::printf("60 views, 2 px: error %.3f mm, CRLB RMS %.3f mm\n", Error(e, scene) * 1e3,
              crlb_rms * 1e3);
  EXPECT_LT(Error(e, scene), 5.0 * crlb_rms);
  EXPECT_LT(Error(e, scene), 3e-3);
  // EM on the same data: sigma_t near 2 px.
  EstimateOptions em;
  const Estimate f = EstimateTip(scene.camera, scene.observations, em);
  ASSERT_TRUE(f.usable) << f.reason;
  EXPECT_LT(Error(f, scene), 5.0 * crlb_rms);
}

TEST(EstimateTip, ThirtyPercentFalseDetections) {
  SceneSpec spec;
  spec.views = 60;
  spec.noise_px = 2.0;
  spec.outlier_fraction = 0.3;
  spec.seed = 5;
  const Scene scene = MakeScene(spec);
  ASSERT_TRUE(scene.all_visible);
  for (Solver solver : {Solver::kCeres, Solver::kNelderMead}) {
    EstimateOptions options;  // sigma_t and m by EM
    options.solver = solver;
    const Estimate e = EstimateTip(scene.camera, scene.observations, options);
    ASSERT_TRUE(e.usable) << e.reason;
    // 5 mm: the brief's bound; the CRLB of the ~42 true detections is below 1 mm.
    std::printf("30 %% false, EM, solver %d: error %.3f mm, sigma_t %.2f px, m %.3f\n",
                static_cast<int>(solver), Error(e, scene) * 1e3, e.sigma_t_px, e.mixing);
    EXPECT_LT(Error(e, scene), 5e-3) << static_cast<int>(solver);
  }
  // Plain least squares (m = 0: every detection Gaussian) against the mixture at fixed parameters.
  const Estimate least_squares = EstimateTip(scene.camera, scene.observations, Fixed(2.0, 0.0));
  const Estimate mixture = EstimateTip(scene.camera, scene.observations, Fixed(2.0, 0.3));
  ASSERT_TRUE(mixture.usable) << mixture.reason;
  EXPECT_LT(Error(mixture, scene), 5e-3);
  std::printf("30 %% false, fixed: mixture %.3f mm, least squares %.3f mm\n",
              Error(mixture, scene) * 1e3, Error(least_squares, scene) * 1e3);
  // The false detections drag least squares by centimetres: at least 5 x the mixture's error.
  EXPECT_GT(Error(least_squares, scene), 5.0 * Error(mixture, scene));
  EXPECT_GT(Error(least_squares, scene), 1e-2);
}

TEST(EstimateDistalTip, TheFartherOfTwoConsistentPointsIsTheTip) {
  // The same 60 views (same seed) of the tip (0.15 m from the hand) and of a chuck on the way to
  // it (0.09 m): a third of the detections on the tip, two thirds recurring on the chuck, 1 px
  // noise. The paper's estimate takes the majority, the chuck; the distal estimate finds that the
  // detections it calls false agree on a point farther from the hand, and takes that.
  SceneSpec spec;
  spec.noise_px = 1.0;
  spec.seed = 11;
  const Scene tip = MakeScene(spec);
  SceneSpec chuck_spec = spec;
  chuck_spec.tip_in_hand_m = 0.6 * spec.tip_in_hand_m;
  const Scene chuck = MakeScene(chuck_spec);
  ASSERT_TRUE(tip.all_visible && chuck.all_visible);
  // View i shows the tip when on_tip(i), else the chuck.
  auto mixed = [&](const std::function<bool(std::size_t)>& on_tip) {
    std::vector<Observation> obs;
    for (std::size_t i = 0; i < tip.observations.size(); ++i)
      obs.push_back(on_tip(i) ? tip.observations[i] : chuck.observations[i]);
    return obs;
  };
  // 2 mm: some 20 detections of 1 px noise at 0.45 m put the point within a millimetre or so
  // (the Cramer-Rao bound of 60 views at 2 px is below 1 mm); the two points are 60 mm apart.
  const std::vector<Observation> third_on_tip = mixed([](std::size_t i) { return i % 3 == 0; });
  const Estimate paper = EstimateTip(tip.camera, third_on_tip, EstimateOptions{});
  ASSERT_TRUE(paper.usable) << paper.reason;
  EXPECT_LT((paper.tip_in_hand_m - chuck.tip_in_hand_m).norm(), 2e-3);
  Estimate other;
  const Estimate distal =
      EstimateDistalTip(tip.camera, third_on_tip, EstimateOptions{}, DistalOptions{}, &other);
  ASSERT_TRUE(distal.usable) << distal.reason;
  EXPECT_LT((distal.tip_in_hand_m - tip.tip_in_hand_m).norm(), 2e-3);
  ASSERT_TRUE(other.usable);
  EXPECT_LT((other.tip_in_hand_m - chuck.tip_in_hand_m).norm(), 2e-3);
  ASSERT_EQ(distal.inlier_probability.size(), third_on_tip.size());
  for (std::size_t i = 0; i < third_on_tip.size(); ++i)  // the tip's detections are its inliers
    EXPECT_EQ(distal.inlier_probability[i] > 0.5, i % 3 == 0) << i;
  // Two thirds on the tip, a third on the chuck: the majority is already the farther point, and
  // the chuck's detections agree on a nearer one, so the paper's estimate stands.
  const std::vector<Observation> two_thirds_on_tip =
      mixed([](std::size_t i) { return i % 3 != 0; });
  const Estimate majority = EstimateTip(tip.camera, two_thirds_on_tip, EstimateOptions{});
  const Estimate kept =
      EstimateDistalTip(tip.camera, two_thirds_on_tip, EstimateOptions{}, DistalOptions{}, &other);
  ASSERT_TRUE(majority.usable && kept.usable);
  EXPECT_EQ(kept.tip_in_hand_m, majority.tip_in_hand_m);
  EXPECT_LT((kept.tip_in_hand_m - tip.tip_in_hand_m).norm(), 2e-3);
  ASSERT_TRUE(other.usable);
  EXPECT_LT((other.tip_in_hand_m - chuck.tip_in_hand_m).norm(), 2e-3);
}

TEST(EstimateDistalTip, RandomFalseDetectionsChangeNothing) {
  // 30 % false detections uniform over the image agree on no point: the estimate is the paper's.
  SceneSpec spec;
  spec.outlier_fraction = 0.3;
  spec.seed = 5;
  const Scene scene = MakeScene(spec);
  const Estimate paper = EstimateTip(scene.camera, scene.observations, EstimateOptions{});
  Estimate other;
  const Estimate distal = EstimateDistalTip(scene.camera, scene.observations, EstimateOptions{},
                                            DistalOptions{}, &other);
  ASSERT_TRUE(paper.usable && distal.usable);
  EXPECT_EQ(distal.tip_in_hand_m, paper.tip_in_hand_m);
  EXPECT_FALSE(other.usable);
}

TEST(EstimateTip, CeresAndNelderMeadReachTheSameOptimum) {
  SceneSpec spec;
  spec.views = 80;
  spec.noise_px = 1.5;
  spec.outlier_fraction = 0.2;
  spec.seed = 9;
  const Scene scene = MakeScene(spec);
  const Estimate ceres = EstimateTip(scene.camera, scene.observations, Fixed(1.5, 0.2));
  const Estimate nm =
      EstimateTip(scene.camera, scene.observations, Fixed(1.5, 0.2, Solver::kNelderMead));
  const Estimate lbfgs =
      EstimateTip(scene.camera, scene.observations, Fixed(1.5, 0.2, Solver::kCeresLbfgs));
  ASSERT_TRUE(ceres.usable && nm.usable && lbfgs.usable);
  // 1e-7 m and 1e-6 in the objective: both converge to ~1e-10 m; the objective's curvature is
  // ~1e7 per m^2, so 1e-7 m is 1e-7 in the objective.
  EXPECT_LT((ceres.tip_in_hand_m - nm.tip_in_hand_m).norm(), 1e-7);
  EXPECT_LT((ceres.tip_in_hand_m - lbfgs.tip_in_hand_m).norm(), 1e-7);
  std::printf("Ceres - Nelder-Mead %.2e m (%.2e), Ceres - L-BFGS %.2e m (%.2e)\n",
              (ceres.tip_in_hand_m - nm.tip_in_hand_m).norm(),
              ceres.log_likelihood - nm.log_likelihood,
              (ceres.tip_in_hand_m - lbfgs.tip_in_hand_m).norm(),
              ceres.log_likelihood - lbfgs.log_likelihood);
  EXPECT_NEAR(ceres.log_likelihood, nm.log_likelihood, 1e-6);
  EXPECT_NEAR(ceres.log_likelihood, lbfgs.log_likelihood, 1e-6);
  // log_likelihood is the negative of NegativeLogPosterior at the estimate.
  EXPECT_NEAR(-ceres.log_likelihood,
              NegativeLogPosterior(scene.camera, scene.observations, ceres.tip_in_hand_m, 1.5,
                                   ceres.sigma_f_px, 0.2, Prior{}),
              1e-9);
  // And it is a minimum: 0.1 mm away in any axis direction is worse.
  for (int c = 0; c < 3; ++c) {
    for (double sign : {-1.0, 1.0}) {
      const Eigen::Vector3d moved = ceres.tip_in_hand_m + sign * 1e-4 * Eigen::Vector3d::Unit(c);
      EXPECT_GT(NegativeLogPosterior(scene.camera, scene.observations, moved, 1.5, ceres.sigma_f_px,
                                     0.2, Prior{}),
                -ceres.log_likelihood);
    }
  }
}

TEST(EstimateTip, EmRecoversSigmaAndMixing) {
  SceneSpec spec;
  spec.views = 100;
  spec.noise_px = 1.5;
  spec.outlier_fraction = 0.25;
  spec.seed = 21;
  const Scene scene = MakeScene(spec);
  int outliers = 0;
  for (bool o : scene.outlier) outliers += o ? 1 : 0;
  const double realised = static_cast<double>(outliers) / spec.views;
  EstimateOptions em_all;
  em_all.estimate_sigma_f = true;
  const Estimate e = EstimateTip(scene.camera, scene.observations, em_all);
  ASSERT_TRUE(e.usable) << e.reason;
  // sigma_t: the ML estimate from ~75 2D residuals has a relative std of 1/sqrt(2 * 75) ~ 8 %, so
  // 0.3 px (20 %) is 2.5 std.
  std::printf("EM: sigma_t %.3f px (1.5), m %.3f (realised %.3f), %d EM iterations\n", e.sigma_t_px,
              e.mixing, realised, e.em_iterations);
  EXPECT_NEAR(e.sigma_t_px, 1.5, 0.3);
  // m against the realised share of false detections: only misclassification is left (a false
  // detection landing within ~3 sigma of the tip's projection: chance ~ 100 * pi 4.5^2 / 307200).
  EXPECT_NEAR(e.mixing, realised, 0.03);
  EXPECT_GT(e.em_iterations, 1);
  // The responsibilities separate the truth: every false detection with w < 0.5 except those near
  // the projection, every true one with w > 0.5.
  int wrong = 0;
  for (int i = 0; i < spec.views; ++i) {
    if ((e.inlier_probability[i] > 0.5) == scene.outlier[i]) ++wrong;
  }
  EXPECT_LE(wrong, 2);
  EXPECT_LT(Error(e, scene), 2e-3);
  // sigma_f: the false detections are uniform over the 640 x 480 image, so their mean squared
  // distance from the centre is (640^2 + 480^2) / 12 and the circular Gaussian's sigma_f is
  // sqrt of half that, 163 px. From ~25 false detections the estimate's relative std is about
  // 1/sqrt(2 * 25) = 14 %: 30 % (2 std) is the tolerance.
  std::printf("EM: sigma_f %.1f px (uniform false detections: 163)\n", e.sigma_f_px);
  EXPECT_NEAR(e.sigma_f_px, 163.3, 0.3 * 163.3);
  // Fixed at the half diagonal by default.
  EXPECT_DOUBLE_EQ(EstimateTip(scene.camera, scene.observations).sigma_f_px, 400.0);
}

TEST(EstimateTip, BodySphereKeepsTheEstimateOut) {
  SceneSpec spec;
  spec.noise_px = 1.0;
  const Scene scene = MakeScene(spec);
  const Estimate free = EstimateTip(scene.camera, scene.observations, Fixed(1.0, 0.05));
  ASSERT_TRUE(free.usable) << free.reason;

  // A sphere containing the unconstrained optimum 1 mm inside its surface (2 cm radius): pushed
  // out by 1 mm the residuals grow by ~1.5 px, so the detections still count as true ones.
  Sphere sphere;
  const Eigen::Vector3d direction = Eigen::Vector3d(1.0, 2.0, 0.5).normalized();
  sphere.centre_m = free.tip_in_hand_m - 0.019 * direction;
  sphere.radius_m = 0.02;
  EstimateOptions options = Fixed(1.0, 0.05);
  options.prior.body_spheres = {sphere};
  // 1e6 per m (1000 nats per mm): steeper than the detections' pull 1 mm from their optimum
  // (curvature ~1e8 per m^2 for 60 views at 1 px: ~1e5 per m), so the optimum sits within the
  // wall's smoothing (0.1 mm) of the sphere.
  options.prior.wall_per_m = 1e6;
  const Estimate e = EstimateTip(scene.camera, scene.observations, options);
  EXPECT_FALSE(e.usable);
  EXPECT_NE(e.reason.find("prior's wall"), std::string::npos) << e.reason;
  EXPECT_NE(e.reason.find("body sphere 0"), std::string::npos) << e.reason;
  const double depth = sphere.radius_m - (e.tip_in_hand_m - sphere.centre_m).norm();
  EXPECT_LT(depth, 1e-4);  // the wall's smoothing length: the force ratio 1e5 / 1e6 of it
  EXPECT_GT(depth, 0.0);   // at the wall, not beyond it
  EXPECT_GT((e.tip_in_hand_m - free.tip_in_hand_m).norm(), 0.9e-3);  // it did move

  // The same with Nelder-Mead: the same constrained optimum (1e-6 m: Nelder-Mead's tolerance is
  // 1e-10 m but the wall's curvature 1e10 per m^2 makes the valley narrow).
  options.solver = Solver::kNelderMead;
  const Estimate nm = EstimateTip(scene.camera, scene.observations, options);
  EXPECT_FALSE(nm.usable);
  EXPECT_LT((nm.tip_in_hand_m - e.tip_in_hand_m).norm(), 1e-6);

  // The default wall (1e4 per m, 10 nats per mm) is weaker than that pull: the estimate stays in
  // the body (0.9 mm deep), and the refusal says so instead of returning a tip inside the body.
  options.solver = Solver::kCeres;
  options.prior.wall_per_m = Prior{}.wall_per_m;
  const Estimate weak = EstimateTip(scene.camera, scene.observations, options);
  EXPECT_FALSE(weak.usable);
  EXPECT_NE(weak.reason.find("prior's wall"), std::string::npos) << weak.reason;
  EXPECT_GT(sphere.radius_m - (weak.tip_in_hand_m - sphere.centre_m).norm(), 0.5e-3);
  std::printf("default wall: %s\n", weak.reason.c_str());

  // A sphere deep around the optimum (2 cm inside): out of it every detection is 30+ px off, so
  // the detections are all false ones there: refused too (for too few inliers).
  options.prior.wall_per_m = 1e6;
  sphere.centre_m = free.tip_in_hand_m;
  options.prior.body_spheres = {sphere};
  const Estimate deep = EstimateTip(scene.camera, scene.observations, options);
  EXPECT_FALSE(deep.usable);
  EXPECT_GT((deep.tip_in_hand_m - sphere.centre_m).norm(), sphere.radius_m - 1e-4) << deep.reason;

  // A sphere away from the tip changes nothing.
  sphere.centre_m = free.tip_in_hand_m + Eigen::Vector3d(0.0, 0.05, 0.0);
  options.prior.body_spheres = {sphere};
  const Estimate away = EstimateTip(scene.camera, scene.observations, options);
  ASSERT_TRUE(away.usable) << away.reason;
  EXPECT_LT((away.tip_in_hand_m - free.tip_in_hand_m).norm(), 1e-9);
}

TEST(EstimateTip, BodyBoxAndMaxDistance) {
  SceneSpec spec;
  spec.noise_px = 1.0;
  const Scene scene = MakeScene(spec);
  const Estimate free = EstimateTip(scene.camera, scene.observations, Fixed(1.0, 0.05));
  ASSERT_TRUE(free.usable) << free.reason;
  // The support's radius 1 mm short of the optimum (0.152 m from the hand's origin).
  EstimateOptions options = Fixed(1.0, 0.05);
  options.prior.wall_per_m = 1e6;
  options.prior.max_distance_m = free.tip_in_hand_m.norm() - 1e-3;
  const Estimate e = EstimateTip(scene.camera, scene.observations, options);
  EXPECT_FALSE(e.usable);
  EXPECT_NE(e.reason.find("max_distance_m"), std::string::npos) << e.reason;
  EXPECT_LT(e.tip_in_hand_m.norm(), options.prior.max_distance_m + 1e-4);

  options.prior.max_distance_m = 1.0;
  Box box;  // the nearest face (z = min) 1 mm from the optimum
  box.min_m = free.tip_in_hand_m - Eigen::Vector3d(0.01, 0.01, 0.001);
  box.max_m = free.tip_in_hand_m + Eigen::Vector3d(0.01, 0.01, 0.03);
  options.prior.body_boxes = {box};
  const Estimate b = EstimateTip(scene.camera, scene.observations, options);
  EXPECT_FALSE(b.usable);
  EXPECT_NE(b.reason.find("body box 0"), std::string::npos) << b.reason;
  // Out through that face: within the wall's smoothing of it.
  EXPECT_LT(b.tip_in_hand_m.z() - box.min_m.z(), 1e-4);
  EXPECT_GT(b.tip_in_hand_m.z() - box.min_m.z(), 0.0);
}

TEST(EstimateTip, CovarianceMatchesTheScatterOfRepeatedTrials) {
  constexpr int kTrials = 80;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d mean_covariance = Eigen::Matrix3d::Zero();
  for (int trial = 0; trial < kTrials; ++trial) {
    SceneSpec spec;
    spec.views = 40;
    spec.noise_px = 2.0;
    spec.outlier_fraction = 0.1;
    spec.seed = 1000 + trial;
    const Scene scene = MakeScene(spec);
    const Estimate e = EstimateTip(scene.camera, scene.observations, Fixed(2.0, 0.1));
    ASSERT_TRUE(e.usable) << e.reason;
    const Eigen::Vector3d d = e.tip_in_hand_m - scene.tip_in_hand_m;
    scatter += d * d.transpose() / kTrials;
    mean_covariance += e.covariance_m2 / kTrials;
  }
  // The trace of an 80-sample scatter has a relative std of about sqrt(2/80) = 16 % when one
  // direction dominates: a factor 1.5 is ~2.5 std.
  const double ratio = scatter.trace() / mean_covariance.trace();
  std::printf("scatter trace %.3e m^2, mean covariance trace %.3e m^2, ratio %.3f\n",
              scatter.trace(), mean_covariance.trace(), ratio);
  EXPECT_GT(ratio, 1.0 / 1.5);
  EXPECT_LT(ratio, 1.5);
}

TEST(EstimateTip, BehindTheCameraIsFiniteAndHandled) {
  SceneSpec spec;
  const Scene scene = MakeScene(spec);
  // 1 m behind the hand along the optical axis: behind the camera in every frame.
  const double value = NegativeLogPosterior(scene.camera, scene.observations,
                                            Eigen::Vector3d(0, 0, -1.0), 2.0, 400.0, 0.1, Prior{});
  EXPECT_TRUE(std::isfinite(value));
  // Even with m = 0 (no false component) the value stays finite.
  EXPECT_TRUE(std::isfinite(NegativeLogPosterior(
      scene.camera, scene.observations, Eigen::Vector3d(0, 0, -1.0), 2.0, 400.0, 0.0, Prior{})));
  // A scene where the camera is 0.2 m from the hand: starts and solver steps cross the camera's
  // plane (the tip is 0.15 m towards the camera) and the estimate is still right.
  Scene near = scene;
  for (Observation& o : near.observations) {
    o.camera_from_hand.translation.z() -= 0.2;
    o.detection_px = near.camera.Project(o.camera_from_hand * near.tip_in_hand_m);
  }
  const Estimate e = EstimateTip(near.camera, near.observations, Fixed(1.0, 0.05));
  ASSERT_TRUE(e.usable) << e.reason;
  EXPECT_LT(Error(e, near), 1e-6);
}

TEST(EstimateTip, Refusals) {
  SceneSpec spec;
  const Scene scene = MakeScene(spec);

  std::vector<Observation> few(scene.observations.begin(), scene.observations.begin() + 5);
  Estimate e = EstimateTip(scene.camera, few);
  EXPECT_FALSE(e.usable);
  EXPECT_EQ(e.reason, "only 5 observations; at least 6 are needed");

  std::vector<Observation> fixed_rotation = scene.observations;
  for (Observation& o : fixed_rotation) {
    o.camera_from_hand.rotation =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()));
  }
  e = EstimateTip(scene.camera, fixed_rotation);
  EXPECT_FALSE(e.usable);
  EXPECT_NE(e.reason.find("the hand's orientation spans only 0 deg"), std::string::npos)
      << e.reason;
  EXPECT_NE(e.reason.find("depth is not observable"), std::string::npos);

  // A 5 degree spread is below the default 10.
  for (std::size_t i = 0; i < fixed_rotation.size(); ++i) {
    fixed_rotation[i].camera_from_hand.rotation = Eigen::Quaterniond(
        Eigen::AngleAxisd(0.1 + (i % 2) * 5.0 * std::numbers::pi / 180, Eigen::Vector3d::UnitX()));
  }
  e = EstimateTip(scene.camera, fixed_rotation);
  EXPECT_FALSE(e.usable);
  EXPECT_NE(e.reason.find("spans only 5 deg"), std::string::npos) << e.reason;
  EXPECT_NEAR(e.rotation_spread_deg, 5.0, 1e-9);

  std::vector<Observation> nan_detection = scene.observations;
  nan_detection[3].detection_px.x() = std::numeric_limits<double>::quiet_NaN();
  e = EstimateTip(scene.camera, nan_detection);
  EXPECT_FALSE(e.usable);
  EXPECT_EQ(e.reason, "observation 3: the detection is not finite");

  std::vector<Observation> nan_pose = scene.observations;
  nan_pose[7].camera_from_hand.translation.y() = std::numeric_limits<double>::infinity();
  e = EstimateTip(scene.camera, nan_pose);
  EXPECT_FALSE(e.usable);
  EXPECT_EQ(e.reason, "observation 7: camera_from_hand is not finite");

  camera::PinholeCamera bad = scene.camera;
  bad.fx_px = 0.0;
  e = EstimateTip(bad, scene.observations);
  EXPECT_FALSE(e.usable);
  EXPECT_EQ(e.reason.rfind("camera: focal length fx", 0), 0u) << e.reason;

  EstimateOptions nan_sigma;
  nan_sigma.sigma_t_px = std::numeric_limits<double>::quiet_NaN();
  e = EstimateTip(scene.camera, scene.observations, nan_sigma);
  EXPECT_FALSE(e.usable);
  EXPECT_NE(e.reason.find("sigma_t_px"), std::string::npos);

  // Only false detections: whatever EM makes of them (chance clusters of rays fitted with a large
  // sigma_t, or m at its limit), the tip is refused. 30 seeds x 3 sizes; in a sweep of 600 such
  // scenes none was usable (9 were with a 40 px ceiling on sigma_t instead of 10 px).
  for (int views : {20, 60, 100}) {
    for (unsigned seed = 0; seed < 30; ++seed) {
      SceneSpec noise_only = spec;
      noise_only.views = views;
      noise_only.outlier_fraction = 1.0;
      noise_only.seed = 500 + seed;
      const Scene random = MakeScene(noise_only);
      e = EstimateTip(random.camera, random.observations);
      EXPECT_FALSE(e.usable) << views << " views, seed " << seed;
      EXPECT_NE(e.reason, "");
    }
  }
  SceneSpec noise_only = spec;
  noise_only.outlier_fraction = 1.0;
  const Scene random = MakeScene(noise_only);
  // And with the parameters fixed: too few inliers.
  e = EstimateTip(random.camera, random.observations, Fixed(2.0, 0.3));
  EXPECT_FALSE(e.usable);
  EXPECT_NE(e.reason.find("inliers"), std::string::npos) << e.reason;
}

}  // namespace
}  // namespace toolframe::tip_estimation
