// The whole detector on the embedded demo dataset (through the loader, as a user's recording), its
// thread independence, and its per-frame failures on bad input.
#include "toolframe/stereo_tip/detector.h"

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "toolframe/dataset/truth.h"
#include "toolframe/stereo_tip/eval.h"

namespace toolframe::stereo_tip {
namespace {

namespace fs = std::filesystem;
using toolframe::testing::SourceDir;
using toolframe::testing::TempDir;

fs::path Demo() { return SourceDir() / "datasets" / "stereo-drill-demo"; }

TEST(Detector, DemoDatasetRegressionBounds) {
  const dataset::Dataset data = dataset::Dataset::Open(Demo());
  const std::vector<Detection> d = DetectAll(data, DetectorOptions{});
  ASSERT_EQ(d.size(), 20u);
  const EvalReport r = Evaluate(dataset::ReadTruth(data.truth_path()), d, EvalOptions{});
  // Measured on 2026-12-13 (docs/results.md): 14 of 17 visible tips found within 10 mm and 10
  // degrees (10 before the bit extension), no false positive of 3, median tip error 1.9 mm (2.6
  // before the surface-to-axis shift). The bounds leave a frame (and 1 mm) of slack so that a
  // harmless change passes and a regression does not.
  EXPECT_GE(r.counts.at("success"), 13);
  EXPECT_LE(r.counts.at("false positive"), 1);
  EXPECT_LT(r.tip_error_mm_success.median, 3.0);
  for (const Detection& x : d) {
    EXPECT_NE(x.status, Status::kFailed) << x.frame_id << ": " << x.reason;
    if (x.status == Status::kFound) {
      ASSERT_TRUE(x.hand_from_tip.has_value());
      EXPECT_GE(x.aspect_ratio, 2.0);
      EXPECT_TRUE(x.checks_passed);
    } else {
      EXPECT_FALSE(x.reason.empty()) << x.frame_id;
    }
  }
}

// A sanity check set so strict that nothing passes rejects every frame the defaults find, each
// naming the check's `reason`, and switched off it changes no default outcome on the demo.
void ExpectStrictRejectsEveryFoundAndOffChangesNothing(const DetectorOptions& strict,
                                                       const DetectorOptions& off,
                                                       const std::string& reason) {
  const dataset::Dataset data = dataset::Dataset::Open(Demo());
  const std::vector<Detection> a = DetectAll(data, strict), b = DetectAll(data, off),
                               c = DetectAll(data, DetectorOptions{});
  ASSERT_EQ(a.size(), c.size());
  ASSERT_EQ(b.size(), c.size());
  int rejected = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_NE(a[i].status, Status::kFound) << a[i].frame_id;
    if (c[i].status == Status::kFound) {
      EXPECT_EQ(a[i].status, Status::kRejected) << a[i].frame_id;
      EXPECT_NE(a[i].reason.find(reason), std::string::npos) << a[i].reason;
      ++rejected;
    }
    EXPECT_EQ(b[i].status, c[i].status) << b[i].frame_id;
  }
  EXPECT_GT(rejected, 10);
}

TEST(Detector, TheWidthCheckRejectsWhatIsWiderThanTheBitsDiameterAllows) {
  // The demo's bit is 6 mm across and its matched mask 8-11 mm wide: allowed half a diameter,
  // nothing passes; at the default (6 diameters) the same frames are found as without the check.
  DetectorOptions strict, off;
  strict.max_width_diameters = 0.5;
  off.max_width_diameters = 0.0;
  ExpectStrictRejectsEveryFoundAndOffChangesNothing(strict, off, "mm wide");
}

TEST(Detector, TheEdgeCheckRejectsATipNearTheImagesEdge) {
  // Check v: with a margin of half the image's height every tip is near the edge; at the
  // default 4 px none of the demo's tips is, so it finds what it finds without the check.
  DetectorOptions strict, off;
  strict.border_margin_px = 240.0;
  off.border_margin_px = 0.0;
  ExpectStrictRejectsEveryFoundAndOffChangesNothing(strict, off, "from the image's edge");
}

// Step 6's surface-to-axis shift moves each 3D point along its own ray, by the set share of the
// dataset's bit radius in depth, and nothing else (the demo's rig is rectified, so its rectified
// frame is the camera's).
TEST(Detector, TheSurfaceToAxisShiftMovesThePointsAlongTheirRays) {
  const dataset::Dataset data = dataset::Dataset::Open(Demo());
  DetectorOptions off;
  off.surface_to_axis_radii = 0.0;
  const std::vector<Detection> a = DetectAll(data, off), b = DetectAll(data, DetectorOptions{});
  ASSERT_EQ(a.size(), b.size());
  const double offset = DetectorOptions{}.surface_to_axis_radii * 0.5 *
                        *data.manifest().frames.front().tool.tip_diameter_m;
  int compared = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!a[i].has_3d || !b[i].has_3d) continue;
    ++compared;
    const Eigen::Vector3d& p = a[i].tip_in_camera;
    // Double rounding only (1e-9 m).
    EXPECT_LT((b[i].tip_in_camera - p * (p.z() + offset) / p.z()).norm(), 1e-9) << a[i].frame_id;
  }
  EXPECT_GE(compared, 14);
}

TEST(Detector, ThreadsDoNotChangeTheResult) {
  const dataset::Dataset data = dataset::Dataset::Open(Demo());
  DetectorOptions one, two;
  two.threads = 2;
  const std::vector<Detection> a = DetectAll(data, one), b = DetectAll(data, two);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].frame_id, b[i].frame_id);
    EXPECT_EQ(a[i].status, b[i].status);
    EXPECT_EQ(a[i].tip_in_camera, b[i].tip_in_camera);  // the same arithmetic: bit-identical
  }
}

TEST(Detector, BadFramesAreFailedRecordsWithAReason) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "d";
  toolframe::testing::CopyTree(Demo(), dir);
  nlohmann::json m = toolframe::testing::ReadJson(dir / "dataset.json");
  m["frames"][1].erase("target_in_camera");
  // The hand 1 m behind the camera.
  m["frames"][2]["camera_from_hand"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, -1, 0, 0, 0, 1};
  fs::remove(dir / m["frames"][3]["files"]["right"].get<std::string>());
  toolframe::testing::WriteJson(dir / "dataset.json", m);
  const dataset::Dataset data = dataset::Dataset::Open(dir);
  const std::vector<Detection> d = DetectAll(data, DetectorOptions{});
  ASSERT_EQ(d.size(), 20u);
  EXPECT_EQ(d[1].status, Status::kFailed);
  EXPECT_NE(d[1].reason.find("target_in_camera"), std::string::npos) << d[1].reason;
  EXPECT_EQ(d[2].status, Status::kFailed);
  EXPECT_NE(d[2].reason.find("behind the camera"), std::string::npos) << d[2].reason;
  EXPECT_EQ(d[3].status, Status::kFailed);
  EXPECT_NE(d[3].reason.find("right"), std::string::npos) << d[3].reason;
  EXPECT_NE(d[0].status, Status::kFailed);  // the run went on
}

TEST(Detector, BadOptionsNameTheFlag) {
  DetectorOptions o;
  o.disparity.block_size = 4;
  EXPECT_NE(o.Problem().find("--sgbm-block-size"), std::string::npos);
  o = DetectorOptions{};
  o.depth_from = "laser";
  EXPECT_NE(o.Problem().find("--depth-from"), std::string::npos);
  EXPECT_EQ(DetectorOptions{}.Problem(), "");
}

}  // namespace
}  // namespace toolframe::stereo_tip
