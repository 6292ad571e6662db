// The whole motion-tip detector on the embedded demo sequence (through the loader), the records'
// round trip, the evaluation's tip radius, and per-frame failures.
#include "toolframe/motion_tip/detector.h"

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "toolframe/dataset/truth.h"
#include "toolframe/motion_tip/eval.h"
#include "toolframe/motion_tip/records.h"

namespace toolframe::motion_tip {
namespace {

namespace fs = std::filesystem;
using toolframe::testing::SourceDir;
using toolframe::testing::TempDir;

fs::path Demo() { return SourceDir() / "datasets" / "motion-drill-demo"; }

TEST(MotionTipDetector, DemoSequenceRegressionBounds) {
  const dataset::Dataset data = dataset::Dataset::Open(Demo());
  DetectorOptions o;
  o.threads = 2;
  const std::vector<Detection> d = DetectAll(data, o);
  ASSERT_EQ(d.size(), 36u);
  for (const Detection& x : d) {
    EXPECT_NE(x.status, Status::kFailed) << x.frame_id << ": " << x.reason;
    EXPECT_FALSE(x.paired_with.empty());
    EXPECT_LE(x.candidates.size(), 1u);  // robot frames: the chosen one only
  }
  EXPECT_EQ(d.back().paired_with, d[d.size() - 2].frame_id);  // the last looks back
  const EvalReport r =
      Evaluate(dataset::ReadTruth(data.truth_path()), data.root(), d, EvalOptions{});
  // Measured on 2026-12-13 (docs/results.md): 27 of 36 chosen candidates within max(5 px, the
  // tip's radius) with the distal choice, 17 of 36 with the paper's strongest (the drill's body
  // and chuck outscore its point). The bounds leave three frames of slack: a regression below
  // them fails.
  EXPECT_EQ(r.robot_visible, 36);
  EXPECT_GE(r.robot_hits, 24);
  o.distal_fraction = 0.0;
  const EvalReport strongest = Evaluate(dataset::ReadTruth(data.truth_path()), data.root(),
                                        DetectAll(data, o), EvalOptions{});
  EXPECT_GE(strongest.robot_hits, 14);
  EXPECT_LT(strongest.robot_hits, r.robot_hits);
}

TEST(MotionTipDetector, ThreadCountDoesNotChangeTheResult) {
  const dataset::Dataset data = dataset::Dataset::Open(Demo());
  DetectorOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const std::vector<Detection> a = DetectAll(data, one), b = DetectAll(data, two);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].candidates.size(), b[i].candidates.size());
    for (std::size_t k = 0; k < a[i].candidates.size(); ++k)
      EXPECT_EQ(a[i].candidates[k].px, b[i].candidates[k].px);
  }
}

TEST(MotionTipDetector, MissingImageIsAFailedRecordAndTheRunGoesOn) {
  TempDir tmp;
  toolframe::testing::CopyTree(Demo(), tmp.path() / "d");
  // A file removed after the dataset was opened is found missing when its frame is read.
  const dataset::Dataset data = dataset::Dataset::Open(tmp.path() / "d");
  fs::remove(tmp.path() / "d" / "images" / "00005.jpg");
  const std::vector<Detection> d = DetectAll(data, DetectorOptions{});
  ASSERT_EQ(d.size(), 36u);
  EXPECT_EQ(d[5].status, Status::kFailed);
  EXPECT_NE(d[5].reason.find("00005.jpg"), std::string::npos) << d[5].reason;
  EXPECT_EQ(d[4].status, Status::kFailed);  // paired with 00005
  EXPECT_NE(d[10].status, Status::kFailed);
}

TEST(MotionTipRecords, RoundTrip) {
  Detection d;
  d.frame_id = "00007";
  d.grasp = "s000";
  d.status = Status::kFound;
  d.paired_with = "00008";
  auto candidate = [](const Eigen::Vector2d& px, double scale, double response) {
    Candidate c;
    c.px = px;
    c.centre_px = px + Eigen::Vector2d(0.5, 0);
    c.scale_px = scale;
    c.response = response;
    return c;
  };
  d.candidates = {candidate({1.5, 2.25}, 4.2, 7.5), candidate({10, 20}, 3, 2)};
  d.edges = 100;
  d.moving_edges = 20;
  d.global_affine = {0, 0, 1, 0, 0, 2};
  d.times.total = 12.5;
  const Detection e = DetectionFromJson(nlohmann::json::parse(DetectionToJson(d).dump()), "f", 1);
  EXPECT_EQ(e.frame_id, d.frame_id);
  EXPECT_EQ(e.paired_with, d.paired_with);
  ASSERT_EQ(e.candidates.size(), 2u);
  EXPECT_EQ(e.candidates[0].px, d.candidates[0].px);  // doubles round-trip exactly in JSON
  EXPECT_EQ(e.candidates[0].centre_px, d.candidates[0].centre_px);
  EXPECT_EQ(e.candidates[1].scale_px, 3.0);
  EXPECT_EQ(e.times.total, 12.5);
  EXPECT_THROW(DetectionFromJson(nlohmann::json::parse(R"({"format": "x"})"), "f", 3), InputError);
  EXPECT_THROW(
      DetectionFromJson(nlohmann::json::parse(R"({"format": "toolframe.motion-tip-detection/1",
                   "frame": "1", "status": "found", "candidates": [{"px": [1]}]})"),
                        "f", 4),
      InputError);
}

TEST(MotionTipEval, HitWithinTheTipsRadiusFromTheLabels) {
  const dataset::Dataset data = dataset::Dataset::Open(Demo());
  const dataset::Truth truth = dataset::ReadTruth(data.truth_path());
  const dataset::TruthFrame& t = truth.frames.front();
  ASSERT_TRUE(t.label_files.count("image"));
  const Eigen::Vector2d tip = t.tip_px.at("image");
  Detection near, far;
  near.frame_id = far.frame_id = t.id;
  near.status = far.status = Status::kFound;
  near.candidates.resize(1);
  far.candidates.resize(1);
  near.candidates[0].px = tip + Eigen::Vector2d(3, 0);
  far.candidates[0].px = tip + Eigen::Vector2d(40, 0);
  EvalOptions o;
  const EvalReport a = Evaluate(truth, data.root(), {near}, o);
  const EvalReport b = Evaluate(truth, data.root(), {far}, o);
  ASSERT_EQ(a.frames.size(), 1u);
  // The drill's bit is 6 mm at ~0.45 m: a few px wide, so the radius from the labels is below
  // the 20 px window's and the tolerance at least the 5 px floor.
  EXPECT_GE(a.frames[0].tolerance_px, 5.0);
  EXPECT_LT(a.frames[0].tolerance_px, 20.0);
  EXPECT_TRUE(a.frames[0].hit);
  EXPECT_FALSE(b.frames[0].hit);
  EXPECT_NEAR(b.frames[0].error_px, 40.0, 1e-9);
}

}  // namespace
}  // namespace toolframe::motion_tip
