// toolframe synth flap-depth: hinge truth, the edge-on phase, depth through the loader, the RGB-D
// noise model's statistics, determinism.
#include "toolframe/synth/flap_depth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "common/test_util.h"
#include "synth/synth_test_util.h"
#include "toolframe/dataset/cloud.h"
#include "toolframe/dataset/dataset.h"
#include "toolframe/dataset/truth.h"
#include "toolframe/dataset/validate.h"

namespace toolframe::synth {
namespace {

namespace fs = std::filesystem;
using toolframe::testing::TempDir;

Eigen::Vector3d Vector3Of(const nlohmann::json& j) {
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

TEST(SynthFlapDepth, HingeTruthEdgeOnPhaseAndDepthThroughTheLoader) {
  TempDir tmp;
  FlapDepthOptions options;
  options.frames = 30;
  options.seed = 2;
  options.write_pcd = true;
  const fs::path out = tmp.path() / "fd";
  WriteFlapDepthDataset(options, out);
  const dataset::Dataset data = dataset::Dataset::Open(out);
  const nlohmann::json truth = toolframe::testing::ReadJson(out / "truth.json");
  const dataset::Truth parsed = dataset::ReadTruth(out / "truth.json");
  ASSERT_EQ(parsed.frames.size(), 30u);
  const Eigen::Vector3d n0 = Vector3Of(truth["frames"][0]["flap_normal_in_camera"]);
  bool seen_invisible_after_visible = false, visible_again = false, was_visible = false;
  for (std::size_t i = 0; i < parsed.frames.size(); ++i) {
    const dataset::TruthFrame& t = parsed.frames[i];
    ASSERT_TRUE(t.hinge.has_value());
    const Eigen::Vector3d n = Vector3Of(truth["frames"][i]["flap_normal_in_camera"]);
    // The flap normal turns about the hinge axis by the flap angle (1e-9: double rounding).
    EXPECT_NEAR(n.dot(t.hinge->axis_in_camera), 0.0, 1e-9);
    EXPECT_NEAR(std::acos(std::clamp(n.dot(n0), -1.0, 1.0)),
                t.hinge->angle_rad - parsed.frames[0].hinge->angle_rad, 1e-7);
    // Right-handed: n0 turned by the angle about the axis (Rodrigues) is n (1e-9).
    const Eigen::Vector3d k = t.hinge->axis_in_camera;
    const double a = t.hinge->angle_rad - parsed.frames[0].hinge->angle_rad;
    const Eigen::Vector3d turned =
        n0 * std::cos(a) + k.cross(n0) * std::sin(a) + k * k.dot(n0) * (1 - std::cos(a));
    EXPECT_NEAR((turned - n).norm(), 0.0, 1e-9);
    // The contact lies on the flap's back face, 2 mm behind its mid-plane.
    const dataset::Frame& frame = data.manifest().frames[i];
    ASSERT_TRUE(frame.contact_in_camera.has_value());
    EXPECT_NEAR((*frame.contact_in_camera - t.hinge->point_in_camera).dot(n), -0.002, 1e-9);
    const bool visible = truth["frames"][i]["flap_visible"].get<bool>();
    if (was_visible && !visible) seen_invisible_after_visible = true;
    if (seen_invisible_after_visible && visible) visible_again = true;
    was_visible = visible;
  }
  // The sweep passes edge-on: the flap disappears from the depth and comes back.
  EXPECT_TRUE(seen_invisible_after_visible);
  EXPECT_TRUE(visible_again);
  // The depth PNG and the PCD of a frame agree through the loader: the same points (1 mm PNG
  // steps; the PCD holds the float depth).
  const dataset::Frame& frame = data.manifest().frames[5];
  dataset::Frame png_only = frame;
  png_only.files.erase("cloud");
  const dataset::OrganizedCloud from_png = dataset::LoadCloud(data, png_only);
  const dataset::OrganizedCloud from_pcd = dataset::LoadCloud(data, frame);
  ASSERT_EQ(from_png.width, 640);
  int compared = 0;
  for (int y = 0; y < 480; y += 7) {
    for (int x = 0; x < 640; x += 7) {
      const std::size_t k = static_cast<std::size_t>(y) * 640 + static_cast<std::size_t>(x);
      const Eigen::Vector3f a = from_png.points_in_camera[k], b = from_pcd.points_in_camera[k];
      if (!a.allFinite() || !b.allFinite()) {
        EXPECT_EQ(a.allFinite(), b.allFinite()) << x << "," << y;
        continue;
      }
      EXPECT_NEAR(a.z(), b.z(), 0.0006) << x << "," << y;  // half a millimetre step + float
      ++compared;
    }
  }
  EXPECT_GT(compared, 4000);
  dataset::ValidateOptions validate;
  validate.progress = false;
  EXPECT_TRUE(dataset::ValidateDataset(out, validate).ok());
}

TEST(SynthFlapDepth, ClutterKeepsClearOfTheSweepingFlap) {
  // Fresh seed 7801's first sweep (scripts/eval_flap.sh's geometry for it) once placed a hammer
  // that the flap swept through. Clutter is now redrawn until it keeps 2 cm from the handle, the
  // hand and the flap (with the finger) at every angle: in the depth, no clutter object's point
  // comes within 1.2 cm of a flap point (2 cm less the depth noise and the boxes' rounding).
  TempDir tmp;
  FlapDepthOptions options;
  options.seed = 7801;
  options.count = 1;
  options.frames = 12;
  options.flap_length_m = 0.072;
  options.flap_width_m = 0.075;
  options.handle_length_m = 0.156;
  options.angle_end_deg = 124;
  const fs::path out = tmp.path() / "clear";
  WriteFlapDepthDataset(options, out);
  const dataset::Dataset data = dataset::Dataset::Open(out);
  int clutter_points = 0;
  double closest = 1e9;
  for (const dataset::Frame& f : data.frames()) {
    const dataset::OrganizedCloud cloud = dataset::LoadCloud(data, f);
    const cv::Mat labels =
        cv::imread((out / "truth" / "labels" / (f.id + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(labels.type(), CV_16UC1);
    std::vector<Eigen::Vector3f> flap, clutter;
    for (int y = 0; y < labels.rows; ++y) {
      for (int x = 0; x < labels.cols; ++x) {
        const Eigen::Vector3f& p =
            cloud.points_in_camera[static_cast<std::size_t>(y) * cloud.width + x];
        if (!p.allFinite()) continue;
        const std::uint16_t l = labels.at<std::uint16_t>(y, x);
        if (l == kLabelTip) flap.push_back(p);
        if (l > kLabelClutter) clutter.push_back(p);  // the objects (the table is kLabelClutter)
      }
    }
    clutter_points += static_cast<int>(clutter.size());
    for (std::size_t i = 0; i < flap.size(); i += 7) {
      for (const Eigen::Vector3f& c : clutter)
        closest = std::min(closest, static_cast<double>((c - flap[i]).norm()));
    }
  }
  EXPECT_GT(clutter_points, 0);  // the scene has clutter in view
  EXPECT_GT(closest, 0.012);
}

TEST(SynthFlapDepth, DepthNoiseHasTheModelledSpreadAndDropsGrazingSurfaces) {
  // A fronto-parallel wall at 1 m: sigma = 0.0012 + 0.0019 * 0.36 = 1.88 mm, plus the disparity
  // quantisation of z^2 / (f b) / 8 = 2.87 mm steps (uniform: step / sqrt(12) = 0.83 mm):
  // 2.06 mm in all. 640 x 480 samples: the sample sd is within 5 % of it.
  const int w = 640, h = 480;
  std::vector<float> depth(static_cast<std::size_t>(w) * h, 1.0f);
  Random random(3);
  ApplyDepthNoise(w, h, 525, 525, 319.5, 239.5, &depth, random);
  double sum = 0, sum2 = 0;
  int n = 0, dropped = 0;
  for (float z : depth) {
    if (z == 0) {
      ++dropped;
      continue;
    }
    sum += z;
    sum2 += static_cast<double>(z) * z;
    ++n;
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 1.0, 0.0005);
  EXPECT_NEAR(sd, 0.00206, 0.00206 * 0.05);
  // Random dropout 0.3 % plus the image border's edge pixels (no neighbour beyond it is not an
  // edge here): between 0.2 and 0.5 %.
  EXPECT_GT(dropped, 0.002 * w * h);
  EXPECT_LT(dropped, 0.005 * w * h);
  // A wall turned 85 degrees about the vertical (z = 1 + slope * X): across the view its pixels
  // are seen at 74 to 90 degrees from its normal. Returns seen at more than 86 degrees are (nearly)
  // all dropped, those below 74 degrees only by the 0.3 % random dropout.
  const double slope = std::tan(85.0 * 3.14159265358979 / 180);
  const Eigen::Vector3d normal = Eigen::Vector3d(-slope, 0, 1).normalized();
  std::vector<float> tilted(static_cast<std::size_t>(w) * h, 0.0f);
  std::vector<double> incidence_deg(tilted.size(), 0.0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const Eigen::Vector3d ray((x - 319.5) / 525.0, (y - 239.5) / 525.0, 1.0);
      const double z = 1.0 / (1.0 - slope * ray.x());
      const std::size_t k = static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x);
      if (z > 0.05 && z < 50.0) {  // the cuts: beyond the view (near), far beyond 86 degrees
        tilted[k] = static_cast<float>(z);
        incidence_deg[k] =
            std::acos(std::abs(normal.dot(ray.normalized()))) * 180 / 3.14159265358979;
      }
    }
  }
  Random random2(4);
  const std::vector<float> before = tilted;
  ApplyDepthNoise(w, h, 525, 525, 319.5, 239.5, &tilted, random2);
  int steep = 0, steep_kept = 0, mild = 0, mild_kept = 0;
  for (std::size_t k = 0; k < tilted.size(); ++k) {
    if (before[k] <= 0) continue;
    if (incidence_deg[k] > 86) {
      ++steep;
      steep_kept += tilted[k] > 0 ? 1 : 0;
    } else if (incidence_deg[k] < 74) {
      ++mild;
      mild_kept += tilted[k] > 0 ? 1 : 0;
    }
  }
  ASSERT_GT(steep, 1000);
  ASSERT_GT(mild, 1000);
  // The incidence is estimated from 1-pixel differences of the (exact) depth, so a few pixels
  // near the 85 degree ramp land on the other side: at most 2 % kept beyond 86 degrees.
  EXPECT_LT(steep_kept, 0.02 * steep);
  EXPECT_GT(mild_kept, 0.99 * mild);
}

TEST(SynthFlapDepth, SameSeedSameBytes) {
  TempDir tmp;
  FlapDepthOptions options;
  options.frames = 4;
  options.seed = 6;
  WriteFlapDepthDataset(options, tmp.path() / "a");
  WriteFlapDepthDataset(options, tmp.path() / "b");
  EXPECT_GT(testing::ExpectSameFiles(tmp.path() / "a", tmp.path() / "b"), 4);
  options.angle_end_deg = -40;
  EXPECT_THROW(WriteFlapDepthDataset(options, tmp.path() / "c"), std::invalid_argument);
}

}  // namespace
}  // namespace toolframe::synth
