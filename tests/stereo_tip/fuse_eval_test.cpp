// Fusion of one grasp's views, the evaluation's outcome classes and statistics, the ROC sweep,
// and detections.jsonl round trips.
#include <gtest/gtest.h>

#include <random>

#include "common/test_util.h"
#include "toolframe/core/error.h"
#include "toolframe/stereo_tip/eval.h"
#include "toolframe/stereo_tip/fuse.h"
#include "toolframe/stereo_tip/records.h"

namespace toolframe::stereo_tip {
namespace {

Rigid3 Tip(const Eigen::Vector3d& t, const Eigen::Vector3d& axis) {
  const Eigen::Vector3d z = axis.normalized();
  const Eigen::Vector3d x = z.unitOrthogonal();
  Eigen::Matrix3d r;
  r << x, z.cross(x), z;
  return Rigid3(r, t);
}

TEST(Fuse, RejectsAnOutlierAndAveragesTheRest) {
  std::mt19937 rng(7);  // reseeded every run
  std::normal_distribution<double> noise(0.0, 0.001);
  const Eigen::Vector3d truth(0.08, 0.04, 0.27), axis(0, 0, 1);
  std::vector<Rigid3> views;
  for (int i = 0; i < 8; ++i) {
    views.push_back(Tip(truth + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)),
                        axis + Eigen::Vector3d(noise(rng), noise(rng), 0) * 20));
  }
  views.push_back(Tip(truth + Eigen::Vector3d(0.05, 0, 0), axis));  // a wrong detection, 5 cm off
  const std::optional<FusedTip> f = FuseViews(views);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->used, 8);
  EXPECT_FALSE(f->inlier.back());
  // The mean of 8 views with 1 mm noise per axis: within 3 sigma / sqrt(8) ~ 1.1 mm per axis.
  EXPECT_LT((f->hand_from_tip.translation - truth).norm(), 0.002);
  EXPECT_LT(std::acos(f->hand_from_tip.RotationMatrix().col(2).dot(axis)), 0.035);
  ASSERT_TRUE(f->covariance.has_value());
  // Covariance of the mean: (1 mm)^2 / 8 per axis, within a factor 3 (8 samples).
  EXPECT_GT((*f->covariance)(0, 0), 1e-6 / 8 / 3);
  EXPECT_LT((*f->covariance)(0, 0), 1e-6 / 8 * 3);
  EXPECT_NEAR((*f->covariance)(5, 5), M_PI * M_PI / 3, 1e-12);  // the roll: not measured
}

TEST(Fuse, OneViewIsThatViewWithoutCovariance) {
  const Rigid3 v = Tip({0.1, 0, 0.2}, {0, 1, 1});
  const std::optional<FusedTip> f = FuseViews({v});
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->used, 1);
  EXPECT_LT((f->hand_from_tip.ToMatrix() - v.ToMatrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_FALSE(f->covariance.has_value());
  EXPECT_FALSE(FuseViews({}).has_value());
}

// Truth and detections for the outcome classes.
struct Case {
  dataset::Truth truth;
  std::vector<Detection> detections;
};

Case Classes() {
  Case c;
  const Eigen::Vector3d tip(0.0, 0.0, 0.5), axis(1, 0, 0);
  auto truth_frame = [&](const std::string& id, bool visible) {
    dataset::TruthFrame f;
    f.id = id;
    f.tip_visible = visible;
    if (visible) {
      f.tip_in_camera = tip;
      f.axis_in_camera = axis;
    }
    c.truth.frames.push_back(f);
  };
  auto detection = [&](const std::string& id, Status status, const Eigen::Vector3d& t,
                       const Eigen::Vector3d& a, double aspect) {
    Detection d;
    d.frame_id = id;
    d.status = status;
    d.has_geometry = d.has_3d = true;
    d.checks_passed = status != Status::kRejected;
    d.aspect_ratio = aspect;
    d.tip_in_camera = t;
    d.axis_in_camera = a.normalized();
    c.detections.push_back(d);
  };
  truth_frame("ok", true);
  detection("ok", Status::kFound, tip + Eigen::Vector3d(0.002, 0, 0), axis, 8.0);
  truth_frame("far", true);
  detection("far", Status::kFound, tip + Eigen::Vector3d(0.03, 0, 0), axis, 5.0);
  truth_frame("turned", true);
  detection("turned", Status::kFound, tip, Eigen::Vector3d(1, 1, 0), 4.0);
  truth_frame("missed", true);
  detection("missed", Status::kNotFound, tip, axis, 1.6);  // right, but below the threshold
  truth_frame("empty", false);
  detection("empty", Status::kFound, tip, axis, 2.5);  // a false positive
  truth_frame("quiet", false);
  detection("quiet", Status::kNotFound, tip, axis, 1.3);
  return c;
}

TEST(Eval, OutcomeClassesAndRates) {
  const Case c = Classes();
  const EvalReport r = Evaluate(c.truth, c.detections, EvalOptions{});
  EXPECT_EQ(r.counts.at("success"), 1);
  EXPECT_EQ(r.counts.at("wrong position"), 1);
  EXPECT_EQ(r.counts.at("wrong orientation"), 1);
  EXPECT_EQ(r.counts.at("not found"), 1);
  EXPECT_EQ(r.counts.at("false positive"), 1);
  EXPECT_EQ(r.counts.at("true negative"), 1);
  EXPECT_DOUBLE_EQ(r.success_rate, 0.25);
  EXPECT_DOUBLE_EQ(r.false_positive_rate, 0.5);
  EXPECT_EQ(r.tip_error_mm.n, 3);
  EXPECT_NEAR(r.tip_error_mm.median, 2.0, 1e-9);  // errors 2, 30, 0 mm
  EXPECT_NEAR(r.axis_error_deg.max, 45.0, 1e-9);
}

TEST(Eval, RocSweepTradesSuccessForFalsePositives) {
  const Case c = Classes();
  const std::vector<RocRow> rows = RocSweep(c.truth, c.detections, EvalOptions{}, 1.2, 3.0, 0.1);
  ASSERT_EQ(rows.size(), 19u);
  EXPECT_NEAR(rows.front().threshold, 1.2, 1e-12);
  EXPECT_NEAR(rows.back().threshold, 3.0, 1e-12);
  // At 1.2 the below-threshold "missed" frame counts as found (a success) and so does "quiet" (a
  // false positive); at 3.0 neither, nor "empty" (aspect 2.5).
  EXPECT_EQ(rows.front().success, 2);
  EXPECT_EQ(rows.front().false_positives, 2);
  EXPECT_EQ(rows.back().success, 1);
  EXPECT_EQ(rows.back().false_positives, 0);
  for (std::size_t i = 1; i < rows.size(); ++i) {
    EXPECT_LE(rows[i].success, rows[i - 1].success);
    EXPECT_LE(rows[i].false_positives, rows[i - 1].false_positives);
  }
}

TEST(Eval, StatisticsAreTheUsualOnes) {
  const ErrorStats s = Stats({1, 2, 3, 4, 100});
  EXPECT_DOUBLE_EQ(s.median, 3);
  EXPECT_DOUBLE_EQ(s.mean, 22);
  EXPECT_DOUBLE_EQ(s.max, 100);
  EXPECT_NEAR(s.p95, 4 + 0.8 * 96, 1e-12);  // linear interpolation at rank 3.8
}

TEST(Records, RoundTripAndMalformedLines) {
  toolframe::testing::TempDir tmp;
  Case c = Classes();
  c.detections[0].hand_from_tip = Tip({0.1, 0.02, 0.3}, {0, 0.2, 1});
  WriteDetections(tmp.path() / "d.jsonl", c.detections);
  const std::vector<Detection> back = ReadDetections(tmp.path() / "d.jsonl");
  ASSERT_EQ(back.size(), c.detections.size());
  for (std::size_t i = 0; i < back.size(); ++i) {
    EXPECT_EQ(back[i].frame_id, c.detections[i].frame_id);
    EXPECT_EQ(back[i].status, c.detections[i].status);
    EXPECT_EQ(back[i].aspect_ratio, c.detections[i].aspect_ratio);  // shortest round trip: exact
    EXPECT_EQ(back[i].tip_in_camera, c.detections[i].tip_in_camera);
  }
  EXPECT_LT((back[0].hand_from_tip->ToMatrix() - c.detections[0].hand_from_tip->ToMatrix())
                .cwiseAbs()
                .maxCoeff(),
            1e-12);
  toolframe::testing::WriteText(tmp.path() / "bad.jsonl", "{\"format\": \"other\"}\n");
  try {
    ReadDetections(tmp.path() / "bad.jsonl");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.pointer(), "line 1: /format");
  }
}

}  // namespace
}  // namespace toolframe::stereo_tip
