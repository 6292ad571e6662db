// The tactile module: the array model and its bench calibration, the features (centre of
// pressure, force, pressure, Hough orientation) on imprints with known answers, the smoothing
// window, the curved fingertip, and reading recordings out of a dataset.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>

#include "toolframe/core/error.h"
#include "toolframe/dataset/manifest.h"
#include "toolframe/tactile/array.h"
#include "toolframe/tactile/features.h"
#include "toolframe/tactile/fingertip.h"
#include "toolframe/tactile/recording.h"

namespace toolframe::tactile {
namespace {

double AngleDiff(double a, double b) {
  double d = std::fmod(a - b, M_PI);
  if (d > M_PI / 2) d -= M_PI;
  if (d < -M_PI / 2) d += M_PI;
  return std::abs(d);
}

// A cable or an edge pressed on the array: point loads every 0.5 mm along a 6 cm line through
// `centre` at `angle`, `total_n` in all.
std::vector<PointLoad> Line(const Eigen::Vector2d& centre, double angle, double total_n) {
  std::vector<PointLoad> loads;
  const Eigen::Vector2d d(std::cos(angle), std::sin(angle));
  const int n = 121;
  for (int k = 0; k < n; ++k)
    loads.push_back({centre + d * (-0.03 + 0.06 * k / (n - 1)), total_n / n});
  return loads;
}

TEST(TactileArray, LoadsKeepTheirForceAndTheModelIsSquashed) {
  const ArrayGeometry g;
  // A 1 N load at the centre, spread 3 mm: the image integrates to 1 N (the Gaussian's tails
  // beyond the 8 cm array are < 1e-30): exact to rounding, 1e-12.
  const Image p = PressureFromLoads(g, {{Eigen::Vector2d(0.001, -0.002), 1.0}}, 0.003);
  EXPECT_NEAR(p.sum() * 1e3 * g.TactelArea(), 1.0, 1e-12);
  const ArrayModel model(g, 42);
  // Squashed: the counts added by 4 kPa are well under 4 x those added by 1 kPa (p_sat 3-5 kPa:
  // ratio 2.4-2.9 instead of 4), and at rest the offset.
  for (int r : {0, 7, 15}) {
    const double c0 = model.Counts(r, r, 0), c1 = model.Counts(r, r, 1), c4 = model.Counts(r, r, 4);
    EXPECT_LT(c4 - c0, 3.0 * (c1 - c0));
    EXPECT_GT(c1, c0);
  }
  std::mt19937 rng(1);
  const Image counts = model.Read(Image::Constant(16, 16, 100.0), &rng);
  EXPECT_LE(counts.maxCoeff(), 4095.0);  // 12 bits
  EXPECT_THROW(model.Read(Image::Zero(8, 8), &rng), std::invalid_argument);
}

TEST(TactileArray, BenchCalibrationRecoversPressureInTheLinearRange) {
  // Calibrated on a bench from 0 to 1 kPa (11 levels x 20 readings): at 0.5 kPa the error per
  // tactel stays below 0.08 kPa (the curvature of 1 - exp(-p / p_sat) against the fitted line is
  // at most ~6 % of the reading at p_sat = 3 kPa, plus noise 6 counts / ~1000 counts/kPa), and
  // the array mean within 0.03 kPa. At 3 kPa, outside the linear range, it under-reads (squash).
  const ArrayGeometry g;
  const ArrayModel model(g, 42);
  std::mt19937 rng(2);
  const ArrayCalibration cal = CalibrateOnBench(model, 1.0, 11, 20, &rng);
  const Image half = cal.Apply(model.Read(Image::Constant(16, 16, 0.5), &rng));
  EXPECT_LT((half.array() - 0.5).abs().maxCoeff(), 0.08);
  EXPECT_NEAR(half.mean(), 0.5, 0.03);
  const Image three = cal.Apply(model.Read(Image::Constant(16, 16, 3.0), &rng));
  EXPECT_LT(three.mean(), 2.7);
  // At rest the calibrated noise: std below 0.025 kPa, so the 0.1 kPa threshold is > 4 sigma.
  const Image rest = cal.Apply(model.Read(Image::Zero(16, 16), &rng));
  const double sd = std::sqrt((rest.array() - rest.mean()).square().mean());
  EXPECT_LT(sd, 0.025);
}

TEST(TactileFeatures, CentreOfPressureHasSubTactelResolution) {
  // Paper 4 Fig. 5: a 2 mm probe moved across one tactel (5 mm) in 0.25 mm steps, pressed with
  // 0.05 N (a peak of ~0.9 kPa under a 3 mm spread: the linear range), read through the noisy
  // array and the bench calibration: the COP tracks it within 1 mm, a fifth of a tactel
  // (measured worst 0.70 mm; 0.60 mm on the exact noise-free image: the region above the
  // threshold is then 2 x 2 tactels, whose centroid pulls toward the block's centre). The force
  // reads low by what lies under the 0.1 kPa threshold (the Gaussian beyond 2.1 sigma, 11 %) and
  // the calibration's curvature: between 75 and 100 % of it (measured 80-94 %).
  const ArrayGeometry g;
  const ArrayModel model(g, 9);
  std::mt19937 rng(4);
  const ArrayCalibration cal = CalibrateOnBench(model, 1.0, 11, 20, &rng);
  double worst = 0, low = 1, high = 0;
  for (int k = 0; k <= 20; ++k) {
    const Eigen::Vector2d probe(-0.0025 + 0.00025 * k, 0.0011);
    const Image p = cal.Apply(model.Read(PressureFromLoads(g, {{probe, 0.05}}, 0.003), &rng));
    const ArrayFeatures f = ExtractFeatures(p, g);
    ASSERT_TRUE(f.contact);
    worst = std::max(worst, (f.cop_m - probe).norm());
    low = std::min(low, f.force_n / 0.05);
    high = std::max(high, f.force_n / 0.05);
    EXPECT_NEAR(f.pressure_kpa, f.force_n / (f.area * g.TactelArea()) * 1e-3, 1e-12);
  }
  std::cout << "[ measured ] COP worst " << worst * 1e3 << " mm, force read " << low * 100 << "-"
            << high * 100 << " % of the load\n";
  EXPECT_LT(worst, 0.001);
  EXPECT_GT(low, 0.75);
  EXPECT_LT(high, 1.0);
}

TEST(TactileFeatures, LargestRegionWinsAndNoiseIsNoContact) {
  const ArrayGeometry g;
  Image p = PressureFromLoads(
      g, {{Eigen::Vector2d(-0.02, -0.02), 1.0}, {Eigen::Vector2d(0.025, 0.025), 0.2}}, 0.002);
  const ArrayFeatures f = ExtractFeatures(p, g);
  EXPECT_EQ(f.regions, 2);
  EXPECT_LT((f.cop_m - Eigen::Vector2d(-0.02, -0.02)).norm(), 0.001);
  EXPECT_FALSE(ExtractFeatures(Image::Constant(16, 16, 0.05), g).contact);
  p(3, 3) = std::nan("");
  EXPECT_THROW(ExtractFeatures(p, g), std::invalid_argument);
  EXPECT_THROW(ExtractFeatures(Image::Zero(4, 4), g), std::invalid_argument);
}

TEST(TactileFeatures, HoughFindsAnEdgesOrientationModuloPi) {
  // A cable pressed across the array at 24 angles over a half turn, through points up to 1 cm
  // off centre, through the noisy calibrated array. The Hough line refined by its tactels'
  // principal axis (the default): within 1.5 degrees at every angle (measured 0.55 with these
  // seeds). The Hough angle alone, 3-degree bins on a region 2-3 tactels thick: within 10
  // (measured 7.1; 6.1 with 1-degree bins), which is why it is refined. No orientation for a
  // round blob.
  const ArrayGeometry g;
  const ArrayModel model(g, 21);
  std::mt19937 rng(6);
  const ArrayCalibration cal = CalibrateOnBench(model, 1.0, 11, 20, &rng);
  std::uniform_real_distribution<double> off(-0.01, 0.01);
  FeatureOptions hough_only;
  hough_only.refine_orientation = false;
  double worst = 0, worst_hough = 0, worst_moments = 0;
  for (int k = 0; k < 24; ++k) {
    const double angle = -M_PI / 2 + M_PI * (k + 0.5) / 24;
    const Image p = cal.Apply(
        model.Read(PressureFromLoads(g, Line({off(rng), off(rng)}, angle, 0.3), 0.002), &rng));
    const ArrayFeatures f = ExtractFeatures(p, g);
    ASSERT_TRUE(f.orientation_rad.has_value()) << k;
    EXPECT_GT(*f.orientation_rad, -M_PI / 2);
    EXPECT_LE(*f.orientation_rad, M_PI / 2);
    worst = std::max(worst, AngleDiff(*f.orientation_rad, angle));
    const ArrayFeatures h = ExtractFeatures(p, g, hough_only);
    ASSERT_TRUE(h.orientation_rad.has_value()) << k;
    worst_hough = std::max(worst_hough, AngleDiff(*h.orientation_rad, angle));
    const std::optional<double> m = MomentOrientation(p);
    ASSERT_TRUE(m.has_value());
    worst_moments = std::max(worst_moments, AngleDiff(*m, angle));
  }
  std::cout << "[ measured ] orientation worst: refined " << worst * 180 / M_PI << " deg, Hough "
            << worst_hough * 180 / M_PI << " deg, whole-region moments "
            << worst_moments * 180 / M_PI << " deg\n";
  EXPECT_LT(worst * 180 / M_PI, 1.5);
  EXPECT_LT(worst_hough * 180 / M_PI, 10.0);
  const Image blob = PressureFromLoads(g, {{Eigen::Vector2d::Zero(), 0.05}}, 0.004);
  EXPECT_FALSE(ExtractFeatures(blob, g).orientation_rad.has_value());
}

TEST(TactileFeatures, MovingAverageOfTenAndOfAnglesAcrossTheWrap) {
  MovingAverage force(10);
  double v = 0;
  for (int k = 1; k <= 12; ++k) v = force.Add(k);
  EXPECT_DOUBLE_EQ(v, 7.5);  // 3..12
  MovingAverage angle(4, true);
  // Angles either side of +-pi/2 average to pi/2 (the same edge), not to 0. 1e-12: rounding.
  angle.Add(M_PI / 2 - 0.1);
  v = angle.Add(-M_PI / 2 + 0.1);
  EXPECT_NEAR(std::abs(v), M_PI / 2, 1e-12);
}

TEST(TactileFingertip, ForceAndContactFromTheTaxels) {
  // A contact on the pad at 20 degrees toward +x, 2 mm along z, pressed with 1 N along its
  // inward normal: the estimated normal within 12 degrees of the true one (12 taxels 30 degrees
  // apart; measured 4.6), the contact within 2 mm (taxels 6 mm apart).
  const FingertipGeometry g = DefaultFingertip();
  ASSERT_EQ(g.taxels.size(), 12u);
  const double a = 20 * M_PI / 180;
  const Eigen::Vector3d n(std::sin(a), std::cos(a), 0);
  const Eigen::Vector3d point = g.radius_m * n + Eigen::Vector3d(0, 0, 0.002);
  const std::vector<double> r = FingertipReadings(g, point, -1.0 * n, 0.004);
  const FingertipFeatures f = ExtractFingertipFeatures(g, r, 0.01);
  ASSERT_TRUE(f.contact);
  EXPECT_LT(std::acos(std::min(1.0, f.normal.dot(n))) * 180 / M_PI, 12.0);
  EXPECT_LT((f.contact_m - point).norm(), 0.002);
  EXPECT_NEAR(f.contact_m.head<2>().norm(), g.radius_m, 1e-12);  // on the surface
  EXPECT_FALSE(ExtractFingertipFeatures(g, std::vector<double>(12, 0.0), 0.01).contact);
  EXPECT_THROW(ExtractFingertipFeatures(g, std::vector<double>(11, 0.0), 0.01),
               std::invalid_argument);
}

nlohmann::json Recording3() {
  return nlohmann::json::parse(R"({
    "format": "toolframe.dataset/1", "name": "r",
    "sensors": {"pads": {"type": "tactile", "layout": {"rows": 2, "cols": 2}, "units": "N"}},
    "frames": [
      {"id": "0", "timestamp_ns": 0, "sensor": "pads", "tactile": {"pads": [1, 2, 3, 4]}, "action": [0.1]},
      {"id": "1", "timestamp_ns": 1, "sensor": "pads", "tactile": {"pads": [2, 2, 3, 4]}, "action": [0.2]},
      {"id": "2", "timestamp_ns": 2, "sensor": "pads", "tactile": {"pads": [3, 2, 3, 4]}, "action": [0.3]}]})");
}

TEST(TactileRecording, ReadsTheMatricesAndNamesWhatIsMissing) {
  nlohmann::json j = Recording3();
  const Recording r =
      ReadRecording(dataset::ParseManifest(j, "dataset.json"), "dataset.json", "", true);
  EXPECT_EQ(r.sensor, "pads");
  ASSERT_EQ(r.readings.rows(), 3);
  EXPECT_EQ(r.readings(2, 0), 3.0);
  EXPECT_EQ(r.actions(1, 0), 0.2);
  j["frames"][1].erase("action");
  try {
    ReadRecording(dataset::ParseManifest(j, "dataset.json"), "dataset.json", "", true);
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.pointer(), "/frames/1/action");
    EXPECT_NE(e.reason().find("missing"), std::string::npos);
  }
  // Without actions asked for, the same recording reads.
  EXPECT_EQ(ReadRecording(dataset::ParseManifest(j, "dataset.json"), "dataset.json", "pads", false)
                .readings.rows(),
            3);
  j["frames"][1]["action"] = {0.2, 0.0};
  EXPECT_THROW(ReadRecording(dataset::ParseManifest(j, "dataset.json"), "dataset.json", "", true),
               InputError);
  EXPECT_THROW(
      ReadRecording(dataset::ParseManifest(j, "dataset.json"), "dataset.json", "cam", true),
      InputError);
}

}  // namespace
}  // namespace toolframe::tactile
