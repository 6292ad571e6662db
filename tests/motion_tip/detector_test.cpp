// The whole motion-tip detector on the embedded demo sequence (through the loader), the records'
// round trip, the evaluation's tip radius, and per-frame failures.
#include "toolframe/motion_tip/detector.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/test_util.h"
#include "toolframe/dataset/hand.h"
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

// dataset::RayToHandShapes' distance: the entry into a box at its near face, into a capsule
// where the ray crosses its axis at right angles (exact there), +infinity past both. The geometry
// as in the test below: the hand 0.5 m ahead, its x along the camera's -z, its z along the
// camera's x. Exact up to double rounding (1e-12 m).
TEST(MotionTipHand, RayEntersTheShapesAtTheirNearSurface) {
  const Rigid3 camera_from_hand(
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY())),
      Eigen::Vector3d(0, 0, 0.5));
  dataset::HandShape box;
  box.kind = dataset::HandShape::Kind::kBox;
  box.a_m = {-0.05, -0.04, -0.01};  // the camera's z from 0.45 to 0.55
  box.b_m = {0.05, 0.04, 0.01};
  EXPECT_NEAR(dataset::RayToHandShapes(camera_from_hand, {0, 0, 1}, {box}, 0.0), 0.45, 1e-12);
  EXPECT_NEAR(dataset::RayToHandShapes(camera_from_hand, {0, 0, 2}, {box}, 0.005), 0.445, 1e-12);
  EXPECT_TRUE(std::isinf(dataset::RayToHandShapes(camera_from_hand, {0.1, 0, 1}, {box}, 0.0)));
  dataset::HandShape capsule;  // the camera's x from -0.2 to 0.04 at depth 0.5, radius 3 cm
  capsule.a_m = {0, 0, -0.2};
  capsule.b_m = {0, 0, 0.04};
  capsule.radius_m = 0.03;
  EXPECT_NEAR(dataset::RayToHandShapes(camera_from_hand, {0, 0, 1}, {capsule}, 0.0), 0.47, 1e-9);
  // Both: the nearer entry.
  EXPECT_NEAR(dataset::RayToHandShapes(camera_from_hand, {0, 0, 1}, {capsule, box}, 0.0), 0.45,
              1e-12);
  EXPECT_TRUE(std::isinf(dataset::RayToHandShapes(camera_from_hand, {0, 0, -1}, {capsule}, 0.0)));
}

TEST(MotionTipHand, RayMeetsTheBoxAndTheCapsuleAndMissesBeside) {
  // The hand 0.5 m in front of the camera, its frame turned 90 degrees about the camera's y: a
  // ray's test happens in the hand frame, so the rotation is exercised.
  const Rigid3 camera_from_hand(
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY())),
      Eigen::Vector3d(0, 0, 0.5));
  HandModel box;
  dataset::HandShape b;
  b.kind = dataset::HandShape::Kind::kBox;
  b.a_m = {-0.05, -0.04, -0.01};
  b.b_m = {0.05, 0.04, 0.01};
  box.shapes = {b};
  // The box's centre straight ahead: a hit. In the camera frame it spans x in [-0.01, 0.01] at
  // z = 0.5 (the hand's z is the camera's x, its x the camera's -z): a ray at x = 0.015 / 0.5
  // misses, and hits with a margin of 1 cm. Exact geometry: the slab test has no tolerance beyond
  // rounding.
  EXPECT_TRUE(RayMeetsHand(camera_from_hand, {0, 0, 1}, box));
  EXPECT_FALSE(RayMeetsHand(camera_from_hand, {0.015 / 0.5, 0, 1}, box));
  EXPECT_TRUE(RayMeetsHand(camera_from_hand, {0.009 / 0.5, 0.039 / 0.5, 1}, box));
  EXPECT_FALSE(RayMeetsHand(camera_from_hand, {0, 0, -1}, box));  // behind the camera
  box.margin_m = 0.01;
  EXPECT_TRUE(RayMeetsHand(camera_from_hand, {0.015 / 0.5, 0, 1}, box));
  // A capsule along the hand's z from -0.2 to 0.04 (the camera's x from -0.2 to 0.04 at depth
  // 0.5), radius 3 cm: a ray 2.5 cm above its middle meets it, 3.5 cm above does not (the ray's
  // closest approach is 0.035 * 0.5 / 0.5012 = 3.49 cm, beyond 3 cm by far more than the ternary
  // search's error of ~1e-12), nor one 1 cm past its end cap (0.04 + 0.03 + 0.01).
  HandModel capsule;
  dataset::HandShape c;
  c.a_m = {0, 0, -0.2};
  c.b_m = {0, 0, 0.04};
  c.radius_m = 0.03;
  capsule.shapes = {c};
  EXPECT_TRUE(RayMeetsHand(camera_from_hand, {-0.08 / 0.5, 0.025 / 0.5, 1}, capsule));
  EXPECT_FALSE(RayMeetsHand(camera_from_hand, {-0.08 / 0.5, 0.035 / 0.5, 1}, capsule));
  EXPECT_FALSE(RayMeetsHand(camera_from_hand, {0.08 / 0.5, 0, 1}, capsule));
  EXPECT_TRUE(RayMeetsHand(camera_from_hand, {0.065 / 0.5, 0, 1}, capsule));
  EXPECT_FALSE(RayMeetsHand(camera_from_hand, {0, 0, 1}, HandModel{}));
}

TEST(MotionTipHand, DatasetShapesReplaceTheCapsuleUnlessTheOptionsSayNot) {
  dataset::Manifest m;
  DetectorOptions o;
  HandModel h = HandModelFor(m, o);  // no shapes in the dataset: the options' capsule
  ASSERT_EQ(h.shapes.size(), 1u);
  EXPECT_EQ(h.shapes[0].radius_m, o.hand_exclusion_radius_m);
  EXPECT_EQ(h.margin_m, 0.0);
  dataset::HandShape b;
  b.kind = dataset::HandShape::Kind::kBox;
  b.b_m = {0.1, 0.1, 0.1};
  m.hand_shapes = {b, b};
  h = HandModelFor(m, o);
  EXPECT_EQ(h.shapes.size(), 2u);
  EXPECT_EQ(h.margin_m, o.hand_shape_margin_m);
  o.use_dataset_hand_shapes = false;
  EXPECT_EQ(HandModelFor(m, o).shapes.size(), 1u);
  o.hand_exclusion_radius_m = 0;
  EXPECT_TRUE(HandModelFor(m, o).shapes.empty());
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

// A tool with two working ends (truth's other_tips extension: a hammer's face and peen): a
// detection at the other end is a hit but not a hit on the first tip; one beside neither is a
// miss; the 3D estimate is scored against the nearer end.
TEST(MotionTipEval, AnotherWorkingEndCountsAndIsReportedApart) {
  const dataset::Dataset data = dataset::Dataset::Open(Demo());
  dataset::Truth truth = dataset::ReadTruth(data.truth_path());
  dataset::TruthFrame& t = truth.frames.front();
  ASSERT_TRUE(t.tip_visible);
  const Eigen::Vector2d tip = t.tip_px.at("image");
  // The other end 60 px to the left; no label pixels there, so its tolerance is the 5 px floor.
  dataset::OtherTipTruth other;
  other.tip_visible = true;
  other.tip_px["image"] = tip - Eigen::Vector2d(60, 0);
  t.other_tips.push_back(other);
  Detection at_other, between;
  at_other.frame_id = between.frame_id = t.id;
  at_other.status = between.status = Status::kFound;
  at_other.candidates.resize(1);
  between.candidates.resize(1);
  at_other.candidates[0].px = tip - Eigen::Vector2d(62, 0);
  between.candidates[0].px = tip - Eigen::Vector2d(30, 0);
  const EvalReport a = Evaluate(truth, data.root(), {at_other}, EvalOptions{});
  ASSERT_EQ(a.frames.size(), 1u);
  EXPECT_TRUE(a.frames[0].hit);
  EXPECT_FALSE(a.frames[0].hit_primary);
  EXPECT_EQ(a.frames[0].tip_index, 1);
  EXPECT_NEAR(a.frames[0].error_px, 2.0, 1e-9);
  EXPECT_NEAR(a.frames[0].tolerance_px, 5.0, 1e-12);
  EXPECT_EQ(a.robot_hits, 1);
  EXPECT_EQ(a.robot_hits_primary, 0);
  const EvalReport b = Evaluate(truth, data.root(), {between}, EvalOptions{});
  EXPECT_FALSE(b.frames[0].hit);
  // The other end hidden: the same detection is a miss again, scored against the first tip.
  truth.frames.front().other_tips[0].tip_visible = false;
  const EvalReport c = Evaluate(truth, data.root(), {at_other}, EvalOptions{});
  EXPECT_FALSE(c.frames[0].hit);
  EXPECT_NEAR(c.frames[0].error_px, 62.0, 1e-9);

  // 3D: an estimate 1 mm from the other end is 1 mm off, not the ends' distance.
  const std::string grasp = truth.grasps.empty() ? std::string() : truth.grasps.begin()->first;
  const Rigid3 hand_from_tip = *truth.HandFromTip(grasp);
  const Eigen::Vector3d end = hand_from_tip.translation + Eigen::Vector3d(0.08, 0, 0);
  truth.other_tips_in_hand[grasp] = {end};
  ToolEstimate tool;
  tool.grasp = grasp;
  tool.tip_in_hand_m = end + Eigen::Vector3d(0, 0.001, 0);
  const EvalReport g = Evaluate(truth, data.root(), {}, EvalOptions{}, {tool});
  ASSERT_EQ(g.grasps.size(), 1u);
  EXPECT_NEAR(g.grasps[0].tip_error_mm, 1.0, 1e-9);
  EXPECT_EQ(g.grasps[0].tip_index, 1);
}

}  // namespace
}  // namespace toolframe::motion_tip
