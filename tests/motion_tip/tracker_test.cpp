// The tip tracker (paper 2, sec. V-VI) on the embedded demo sequence, given the true tip and a tip
// 2 cm off: it follows the tip, and corrects a wrong estimate toward the truth.
#include "toolframe/motion_tip/tracker.h"

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "toolframe/dataset/truth.h"
#include "toolframe/motion_tip/eval.h"

namespace toolframe::motion_tip {
namespace {

struct TrackRun {
  int visible = 0, hits = 0, closer = 0;
  double visual_error_mm = 0;  // median over frames of |tip_visual - truth|
};

TrackRun TrackDemo(const Eigen::Vector3d& offset_m, const TrackerOptions& options = {}) {
  const dataset::Dataset data =
      dataset::Dataset::Open(toolframe::testing::SourceDir() / "datasets" / "motion-drill-demo");
  const dataset::Truth truth = dataset::ReadTruth(data.truth_path());
  DetectorOptions o;
  o.threads = 2;
  const std::vector<Detection> d = DetectAll(data, o);
  std::vector<const Detection*> grasp;
  for (const Detection& x : d) grasp.push_back(&x);
  const Eigen::Vector3d true_tip = truth.HandFromTip(d.front().grasp)->translation;
  const std::vector<TrackResult> r = TrackGrasp(data, grasp, true_tip + offset_m, options);
  TrackRun run;
  std::vector<double> visual;
  for (const TrackResult& t : r) {
    const dataset::TruthFrame* f = truth.FindFrame(t.frame_id);
    Eigen::Vector2d tip;
    double tol = 0;
    if (!t.tracked || !f || !TipAndTolerance(*f, data.root(), EvalOptions{}, &tip, &tol)) continue;
    ++run.visible;
    run.hits += (t.tracked_px - tip).norm() <= tol;
    run.closer += (t.tracked_px - tip).norm() < (t.predicted_px - tip).norm();
    visual.push_back(1000 * (t.tip_visual_in_hand_m - true_tip).norm());
  }
  std::sort(visual.begin(), visual.end());
  run.visual_error_mm = visual.empty() ? 1e9 : visual[visual.size() / 2];
  return run;
}

TEST(TipTracker, FollowsTheTipGivenTheTrueEstimate) {
  const TrackRun r = TrackDemo(Eigen::Vector3d::Zero());
  std::printf("[ measured ] true tip: %d of %d tracked within tolerance\n", r.hits, r.visible);
  // Measured 2026-12-13: 22 of 36 (the prediction itself is exact here: the appearance model of
  // the drill's thin point pulls the track off it in a third of the frames; docs/motion-tip.md).
  // A regression bound with three frames of slack.
  ASSERT_EQ(r.visible, 36);
  EXPECT_GE(r.hits, 19);
}

TEST(TipTracker, CorrectsATipTwoCentimetresOff) {
  // The estimate 2 cm off along the hand's x: the prediction lands ~25 px from the tip.
  const TrackRun r = TrackDemo(Eigen::Vector3d(0.02, 0, 0));
  std::printf(
      "[ measured ] 2 cm off: %d of %d within tolerance, %d closer than the prediction, "
      "visual re-estimate median %.1f mm from the truth\n",
      r.hits, r.visible, r.closer, r.visual_error_mm);
  ASSERT_EQ(r.visible, 36);
  // Measured 2026-12-13: 21 of 36 tracked pixels nearer the truth than the prediction, the visual
  // re-estimate's median 17.0 mm from the truth (from 20 mm): a partial correction on the drill.
  // Bounds: more than half the frames nearer, and the re-estimate nearer than the offset.
  EXPECT_GE(r.closer, 19);
  EXPECT_LT(r.visual_error_mm, 19.5);
}

}  // namespace
}  // namespace toolframe::motion_tip
