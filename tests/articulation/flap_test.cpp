// The flap tracker end to end on synth flap-depth sweeps (seeds outside development's 901-906),
// its evaluation, and its refusals.
#include "toolframe/articulation/flap.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/test_util.h"
#include "toolframe/articulation/eval.h"
#include "toolframe/articulation/records.h"
#include "toolframe/dataset/dataset.h"
#include "toolframe/dataset/truth.h"
#include "toolframe/synth/flap_depth.h"

namespace toolframe::articulation {
namespace {

namespace fs = std::filesystem;
using toolframe::testing::TempDir;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// The synthetic hand's self-filter box (synth's Hand(), hand frame).
FlapOptions SynthOptions() {
  FlapOptions o;
  o.crop.self_boxes = {{Eigen::Vector3d(-0.05, -0.05, -0.2), Eigen::Vector3d(0.05, 0.05, 0.095)}};
  o.threads = 2;
  return o;
}

fs::path MakeSweep(const fs::path& dir, std::uint64_t seed, int frames, double end_deg = 110.0) {
  synth::FlapDepthOptions s;
  s.seed = seed;
  s.frames = frames;
  s.angle_end_deg = end_deg;
  synth::WriteFlapDepthDataset(s, dir);
  return dir;
}

TEST(Flap, RecoversTheHingeAngleAndLengthsOfASweep) {
  TempDir tmp;
  const fs::path d = MakeSweep(tmp.path() / "sweep", 31, 36);
  const dataset::Dataset data = dataset::Dataset::Open(d);
  const FlapRun run = RunFlap(data, SynthOptions());
  ASSERT_EQ(run.frames.size(), 36u);
  ASSERT_EQ(run.grasps.size(), 1u);
  const GraspResult& g = run.grasps[0];
  ASSERT_TRUE(g.usable) << g.reason;
  const dataset::Truth truth = dataset::ReadTruth(data.truth_path());
  const dataset::Frame& f0 = data.frame(0);
  const dataset::HingeTruth& h = *truth.frames[0].hinge;
  // The issue's targets as the tolerances (development measured about 0.3 deg and 0.3 mm).
  const Eigen::Vector3d k = f0.camera_from_hand.rotation * g.axis_in_hand;
  EXPECT_LT(std::acos(std::min(1.0, std::abs(k.dot(h.axis_in_camera)))) / kDeg, 1.0);
  Eigen::Vector3d off = f0.camera_from_hand * g.axis_point_in_hand_m - h.point_in_camera;
  off -= h.axis_in_camera * h.axis_in_camera.dot(off);
  EXPECT_LT(off.norm(), 0.005);
  // L2: the contact's distance from the hinge line, the synth's l2_m (5 mm).
  EXPECT_NEAR(g.l2_in_hand_m.norm(), *truth.frames[0].l2_m, 0.005);
  EXPECT_NEAR(g.l1_in_hand_m.norm(), g.axis_point_in_hand_m.norm(), 1e-12);
  // The angle range seen: 0..110 degrees (3 degrees: the smoother at the sweep's ends).
  EXPECT_NEAR(g.theta_min_rad / kDeg, 0.0, 3.0);
  EXPECT_NEAR(g.theta_max_rad / kDeg, 110.0, 3.0);
  // Per-frame records: the edge-on phase is there (frames without the flap) and still tracked.
  int hidden = 0;
  for (const FrameRecord& r : run.frames) hidden += r.flap_visible ? 0 : 1;
  EXPECT_GT(hidden, 0);
  // Evaluation: theta RMS within 2 degrees (the target); the axis converged.
  std::vector<FinalEstimate> finals = {{"", true, g.axis_in_hand, g.axis_point_in_hand_m}};
  const FlapEvalReport report = EvaluateFlap(data, truth, run.frames, finals, FlapEvalOptions{});
  EXPECT_LT(report.theta_rms_deg, 2.0);
  EXPECT_LT(report.final_axis_error_deg.max, 1.0);
  EXPECT_EQ(report.grasps_axis_converged, 1);
  // Records round-trip through flap.jsonl.
  WriteFrameRecords(tmp.path() / "flap.jsonl", run.frames);
  const std::vector<FrameRecord> back = ReadFrameRecords(tmp.path() / "flap.jsonl");
  ASSERT_EQ(back.size(), run.frames.size());
  for (std::size_t i = 0; i < back.size(); ++i) {
    EXPECT_EQ(back[i].frame_id, run.frames[i].frame_id);
    EXPECT_EQ(back[i].axis_valid, run.frames[i].axis_valid);
    EXPECT_NEAR(back[i].theta_rad, run.frames[i].theta_rad, 1e-12);
  }
  const FlapEvalReport again = EvaluateFlap(data, truth, back, finals, FlapEvalOptions{});
  EXPECT_NEAR(again.theta_rms_deg, report.theta_rms_deg, 1e-9);
}

TEST(Flap, ANarrowFlapWithoutAPartOfItsOwnIsMeasuredFromTheContactPatch) {
  // A 6 x 3.5 cm flap: its normals form no blob of their own for the first ~25 degrees (one
  // part). The flap is then the plane of the tool points around the contact, the reference the
  // patch at rest; without them the angle stays 0 there (errors of 5-25 degrees).
  TempDir tmp;
  synth::FlapDepthOptions s;
  s.seed = 35;
  s.frames = 30;
  s.angle_end_deg = 100;
  s.flap_length_m = 0.06;
  s.flap_width_m = 0.035;
  synth::WriteFlapDepthDataset(s, tmp.path() / "narrow");
  const dataset::Dataset data = dataset::Dataset::Open(tmp.path() / "narrow");
  const FlapRun run = RunFlap(data, SynthOptions());
  const dataset::Truth truth = dataset::ReadTruth(data.truth_path());
  int one_part = 0;
  for (std::size_t i = 0; i < run.frames.size(); ++i) {
    const double angle = truth.frames[i].hinge->angle_rad / kDeg;
    if (run.frames[i].parts != 1 || angle < 5 || angle > 25) continue;
    ++one_part;
    // 2.5 degrees: seeds 35 and 36 measured at most 1.5 on these frames.
    EXPECT_NEAR(run.frames[i].theta_causal_rad / kDeg, angle, 2.5) << run.frames[i].frame_id;
  }
  EXPECT_GE(one_part, 4);  // the case is really exercised
  ASSERT_TRUE(run.grasps[0].usable) << run.grasps[0].reason;
}

TEST(Flap, AFlapThatNeverMovesIsUnusableWithTheReason) {
  TempDir tmp;
  const fs::path d = MakeSweep(tmp.path() / "still", 32, 8, 3.0);
  const FlapRun run = RunFlap(dataset::Dataset::Open(d), SynthOptions());
  ASSERT_EQ(run.grasps.size(), 1u);
  EXPECT_FALSE(run.grasps[0].usable);
  EXPECT_NE(run.grasps[0].reason.find("never turned"), std::string::npos) << run.grasps[0].reason;
}

TEST(Flap, NoContactPointIsUnusableWithTheReason) {
  TempDir tmp;
  const fs::path d = MakeSweep(tmp.path() / "nocontact", 33, 8);
  nlohmann::json m = toolframe::testing::ReadJson(d / "dataset.json");
  for (auto& f : m["frames"]) f.erase("contact_in_camera");
  toolframe::testing::WriteJson(d / "dataset.json", m);
  const FlapRun run = RunFlap(dataset::Dataset::Open(d), SynthOptions());
  EXPECT_FALSE(run.grasps[0].usable);
  EXPECT_NE(run.grasps[0].reason.find("contact_in_camera"), std::string::npos)
      << run.grasps[0].reason;
}

TEST(Flap, AnAllNanFrameFailsWithTheFileTheRestRuns) {
  TempDir tmp;
  const fs::path d = MakeSweep(tmp.path() / "nan", 34, 8);
  cv::imwrite((d / "depth" / "00003.png").string(), cv::Mat::zeros(480, 640, CV_16UC1));
  const FlapRun run = RunFlap(dataset::Dataset::Open(d), SynthOptions());
  ASSERT_EQ(run.frames.size(), 8u);
  EXPECT_EQ(run.frames[3].status, FrameStatus::kFailed);
  EXPECT_NE(run.frames[3].reason.find("no finite point"), std::string::npos)
      << run.frames[3].reason;
  EXPECT_NE(run.frames[3].reason.find("00003"), std::string::npos) << run.frames[3].reason;
  EXPECT_EQ(run.frames[2].status, FrameStatus::kOk);
  EXPECT_EQ(run.grasps[0].frames_failed, 1);
}

TEST(Flap, AnUnorganizedCloudIsRefusedForTheIntegralImageNormals) {
  TempDir tmp;
  const fs::path d = tmp.path() / "flat";
  fs::create_directories(d / "clouds");
  {
    std::ofstream pcd(d / "clouds" / "0.pcd");
    pcd << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH "
           "400\n"
           "HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 400\nDATA ascii\n";
    for (int i = 0; i < 400; ++i) pcd << 0.001 * (i % 20) << " " << 0.001 * (i / 20) << " 0.5\n";
  }
  toolframe::testing::WriteJson(
      d / "dataset.json", nlohmann::json::parse(R"({"format": "toolframe.dataset/1", "name": "flat",
        "sensors": {"rgbd": {"type": "rgbd", "intrinsics": {"width": 400, "height": 1, "fx": 500,
          "fy": 500, "cx": 200, "cy": 0}, "depth_scale_m": 0.001}},
        "frames": [{"id": "0", "timestamp_ns": 0, "sensor": "rgbd", "files": {"cloud": "clouds/0.pcd"},
          "camera_from_hand": [1,0,0,0, 0,1,0,0, 0,0,1,0.5, 0,0,0,1],
          "contact_in_camera": [0, 0, 0.5]}]})"));
  const FlapRun run = RunFlap(dataset::Dataset::Open(d), SynthOptions());
  ASSERT_EQ(run.frames.size(), 1u);
  EXPECT_EQ(run.frames[0].status, FrameStatus::kFailed);
  EXPECT_NE(run.frames[0].reason.find("unorganized"), std::string::npos) << run.frames[0].reason;
  EXPECT_FALSE(run.grasps[0].usable);
  EXPECT_NE(run.grasps[0].reason.find("no frame's cloud could be used"), std::string::npos);
}

TEST(Flap, OptionsAreChecked) {
  FlapOptions o;
  EXPECT_EQ(o.Problem(), "");
  o.bins = 2;
  EXPECT_NE(o.Problem().find("--bins"), std::string::npos);
  o = FlapOptions{};
  o.crop.roi.max_m.x() = -1;
  EXPECT_NE(o.Problem().find("--roi"), std::string::npos);
  o = FlapOptions{};
  o.filter.fixed_gain = 2;
  EXPECT_NE(o.Problem().find("--kalman-gain"), std::string::npos);
}

}  // namespace
}  // namespace toolframe::articulation
