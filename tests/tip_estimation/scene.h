// Synthetic scenes for the tip estimator's tests and benchmark: a camera at the origin
// (640 x 480, f = 550 px, mild OpenCV distortion), the hand about 0.45 m in front, the tip about
// 0.15 m from the hand's origin, the hand swinging like a wrist about two axes (a Lissajous sweep
// of +-swing_x_deg about the camera's x axis and +-swing_y_deg about its y axis, plus a little
// random jitter). Detections: the tip's projection plus Gaussian noise; exactly
// round(outlier_fraction * views) of them, chosen at random, replaced by false detections uniform
// over the image. Everything seeded (std::mt19937).
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "toolframe/camera/pinhole.h"
#include "toolframe/tip_estimation/estimator.h"

namespace toolframe::tip_estimation::testing {

struct SceneSpec {
  int views = 60;
  double noise_px = 2.0;
  double outlier_fraction = 0.0;
  double swing_x_deg = 35.0;
  double swing_y_deg = 45.0;
  Eigen::Vector3d tip_in_hand_m = Eigen::Vector3d(0.02, -0.015, -0.15);
  bool distortion = true;
  unsigned seed = 1;
};

struct Scene {
  camera::PinholeCamera camera;
  std::vector<Observation> observations;
  std::vector<bool> outlier;  // truth: a false detection
  Eigen::Vector3d tip_in_hand_m;
  bool all_visible = true;  // every true tip projection inside the image
};

inline camera::PinholeCamera TestCamera(bool distortion) {
  camera::PinholeCamera camera;
  camera.width_px = 640;
  camera.height_px = 480;
  camera.fx_px = 550.0;
  camera.fy_px = 550.0;
  camera.cx_px = 322.0;
  camera.cy_px = 237.5;
  if (distortion) camera.distortion = {-0.12, 0.05, 0.001, -0.0005, -0.01};
  return camera;
}

inline Scene MakeScene(const SceneSpec& spec) {
  std::mt19937 rng(spec.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Scene scene;
  scene.camera = TestCamera(spec.distortion);
  scene.tip_in_hand_m = spec.tip_in_hand_m;
  constexpr double kDeg = std::numbers::pi / 180.0;
  std::vector<int> order(spec.views);
  for (int i = 0; i < spec.views; ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), rng);
  const int false_count = static_cast<int>(std::lround(spec.outlier_fraction * spec.views));
  scene.outlier.assign(spec.views, false);
  for (int k = 0; k < false_count; ++k) scene.outlier[order[k]] = true;
  for (int i = 0; i < spec.views; ++i) {
    const double phase = 2.0 * std::numbers::pi * i / spec.views;
    const double ax = spec.swing_x_deg * kDeg * std::sin(phase) + 1.0 * kDeg * normal(rng);
    const double ay =
        spec.swing_y_deg * kDeg * std::sin(2.0 * phase + 0.4) + 1.0 * kDeg * normal(rng);
    const Eigen::Matrix3d rotation = (Eigen::AngleAxisd(ax, Eigen::Vector3d::UnitX()) *
                                      Eigen::AngleAxisd(ay, Eigen::Vector3d::UnitY()))
                                         .toRotationMatrix();
    const Eigen::Vector3d translation =
        Eigen::Vector3d(0.01, 0.02, 0.45) +
        0.005 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    Observation o;
    o.camera_from_hand = Rigid3(rotation, translation);
    const Eigen::Vector2d truth = scene.camera.Project(o.camera_from_hand * spec.tip_in_hand_m);
    if (!(truth.x() >= 0 && truth.x() <= 639 && truth.y() >= 0 && truth.y() <= 479)) {
      scene.all_visible = false;
    }
    if (scene.outlier[i]) {
      o.detection_px = Eigen::Vector2d(640.0 * unit(rng) - 0.5, 480.0 * unit(rng) - 0.5);
    } else {
      o.detection_px = truth + spec.noise_px * Eigen::Vector2d(normal(rng), normal(rng));
    }
    scene.observations.push_back(o);
  }
  return scene;
}

// The Cramer-Rao bound of the tip (m^2) for Gaussian noise of noise_px on every true detection and
// known outliers left out: the inverse Fisher information sum J^T J / sigma^2 at the truth.
inline Eigen::Matrix3d CramerRao(const Scene& scene, double noise_px) {
  Eigen::Matrix3d fisher = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < scene.observations.size(); ++i) {
    if (scene.outlier[i]) continue;
    const Rigid3& t = scene.observations[i].camera_from_hand;
    Eigen::Matrix<double, 2, 3> j;
    ProjectWithJacobian(scene.camera, t * scene.tip_in_hand_m, &j);
    const Eigen::Matrix<double, 2, 3> jh = j * t.RotationMatrix();
    fisher += jh.transpose() * jh / (noise_px * noise_px);
  }
  return fisher.inverse();
}

}  // namespace toolframe::tip_estimation::testing
