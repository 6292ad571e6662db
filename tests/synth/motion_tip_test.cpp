// toolframe synth motion-tip: truth through the loader, the tip moving and visible, determinism,
// validation, bad options.
#include "toolframe/synth/motion_tip.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "common/test_util.h"
#include "synth/synth_test_util.h"
#include "toolframe/dataset/dataset.h"
#include "toolframe/dataset/truth.h"
#include "toolframe/dataset/validate.h"
#include "toolframe/render/mesh.h"
#include "toolframe/synth/scene_parts.h"

namespace toolframe::synth {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using toolframe::testing::TempDir;

MotionTipOptions SmallMotion(const std::string& tool, std::uint64_t seed) {
  MotionTipOptions o;
  o.tool = tool;
  o.seed = seed;
  o.frames = 12;
  o.width_px = 320;
  o.height_px = 240;
  o.focal_px = 275.0;
  return o;
}

TEST(SynthMotionTip, TruthHoldsThroughTheLoaderForTheDrillAndAMesh) {
  for (const std::string tool :
       {"drill", "screwdriver", "drill+orbit", "nut-screwdriver", "flat-brush"}) {
    TempDir tmp;
    const fs::path out = tmp.path() / "mt";
    MotionTipOptions options = SmallMotion(tool == "drill+orbit" ? "drill" : tool, 3);
    if (tool == "drill+orbit") options.camera_orbit_deg = 15.0;  // the camera moves as well
    const SynthSummary summary = WriteMotionTipDataset(options, out);
    EXPECT_EQ(summary.frames, 12);
    const dataset::Dataset data = dataset::Dataset::Open(out);
    const dataset::Truth truth = dataset::ReadTruth(out / "truth.json");
    const camera::PinholeCamera& camera = data.MonoCalibrationOf("camera");
    const Rigid3 hand_from_tip = *truth.HandFromTip("s000");
    double travel_px = 0.0;
    Eigen::Vector2d first = Eigen::Vector2d::Zero();
    int visible = 0;
    for (const dataset::Frame& frame : data.manifest().frames) {
      const dataset::TruthFrame* t = truth.FindFrame(frame.id);
      ASSERT_NE(t, nullptr);
      // The fixed grasp and this frame's hand pose give the tip; it projects onto tip_px.
      const Eigen::Vector3d tip = frame.camera_from_hand * hand_from_tip.translation;
      EXPECT_LT((tip - *t->tip_in_camera).norm(), 1e-9) << tool << " " << frame.id;  // rounding
      EXPECT_LT((camera.Project(tip) - t->tip_px.at("image")).norm(), 0.01) << tool;
      if (frame.index == 0) first = t->tip_px.at("image");
      travel_px = std::max(travel_px, (t->tip_px.at("image") - first).norm());
      if (t->tip_visible) {
        ++visible;
        const cv::Mat labels = cv::imread((out / "truth" / "labels" / (frame.id + ".png")).string(),
                                          cv::IMREAD_UNCHANGED);
        const Eigen::Vector2d px = t->tip_px.at("image");
        bool tip_label = false;
        for (int dy = -2; dy <= 2; ++dy) {
          for (int dx = -2; dx <= 2; ++dx) {
            const int x = static_cast<int>(std::lround(px.x())) + dx;
            const int y = static_cast<int>(std::lround(px.y())) + dy;
            tip_label = tip_label || (x >= 0 && y >= 0 && x < labels.cols && y < labels.rows &&
                                      labels.at<std::uint16_t>(y, x) == kLabelTip);
          }
        }
        EXPECT_TRUE(tip_label) << tool << " " << frame.id;
      }
    }
    // The wrist swings: the tip moves across the image (12 frames = 0.4 s of the swing).
    EXPECT_GT(travel_px, 10.0) << tool;
    EXPECT_GT(visible, 6) << tool << ": the tip is meant to stay in view most of the time";
    dataset::ValidateOptions validate;
    validate.progress = false;
    EXPECT_TRUE(dataset::ValidateDataset(out, validate).ok()) << tool;
  }
}

// A mesh tool's tip is the centre of its far end: for a bar with a flat end (a hex key's face, a
// hammer's head) the face's centre, not whichever corner comes first in the file, and the end's
// half-extent is the corners' distance from it.
TEST(SynthMotionTip, AMeshToolsTipIsTheCentreOfItsFarEnd) {
  const render::TriangleMesh bar = render::MakeBox({0.2, 0.03, 0.02});  // centred, long along x
  const internal::HeldTool held = internal::MeshTool(bar, false);
  const Eigen::Vector3d tip = held.tool_from_tip.translation;
  // Exact geometry up to float rounding of the mesh (1e-6 m).
  EXPECT_NEAR(std::abs(tip.x()), 0.1, 1e-6);
  EXPECT_NEAR(tip.y(), 0.0, 1e-6);
  EXPECT_NEAR(tip.z(), 0.0, 1e-6);
  EXPECT_NEAR(held.end_radius_m, std::hypot(0.015, 0.01), 1e-6);
  // The end face's triangles are the tip part although their corners are 1.8 cm from its centre
  // (beyond the 1.5 cm radius): the triangle, not its vertices, is within it.
  EXPECT_FALSE(held.tip_part.indices.empty());
}

// The held-out flat brush: its tip is the centre of the bristles' straight end, the farthest
// point of the brush along its axis (the middle strips are full length, the others up to 1.5 mm
// shorter), its end's half-extent half the width, and the bristles are drawn in their own colours.
TEST(SynthMotionTip, AFlatBrushsTipIsTheCentreOfItsBristlesEnd) {
  const internal::HeldTool held = internal::FlatBrushTool(0.025);
  const Eigen::Vector3d tip = held.tool_from_tip.translation;
  // Exact geometry up to float rounding of the mesh (1e-6 m).
  EXPECT_NEAR(tip.x(), 0.045, 1e-6);
  EXPECT_NEAR(tip.y(), 0.0, 1e-6);
  EXPECT_NEAR(tip.z(), 0.0, 1e-6);
  EXPECT_NEAR(held.end_radius_m, 0.0125, 1e-12);
  EXPECT_FALSE(held.tip_is_metal);
  EXPECT_NEAR(held.tool_from_tip.RotationMatrix().col(2).x(), 1.0, 1e-9);  // z out of the tip
  float farthest = -1.0f, nearest_tip = 1.0f;
  bool ragged = false;  // some strip ends short of the tip
  for (const Eigen::Vector3f& p : held.tip_part.positions) {
    farthest = std::max(farthest, p.x());
    nearest_tip = std::min(nearest_tip, p.x());
    ragged = ragged || (p.x() > 0.04f && p.x() < 0.0449f);
  }
  for (const Eigen::Vector3f& p : held.body.positions) EXPECT_LT(p.x(), 0.03f);
  EXPECT_NEAR(farthest, 0.045f, 1e-6f);
  EXPECT_GE(nearest_tip, -1e-6f) << "the ferrule and handle are no tip part";
  EXPECT_TRUE(ragged);
}

// A hammer (a handle along y, a head across it along x at the far end, a blunt face at -x and a
// thin peen at +x): its tip is the face's centre, its other tip the peen's, and both ends'
// triangles are its tip part.
TEST(SynthMotionTip, AHammersFaceIsItsTipAndItsPeenTheOther) {
  render::TriangleMesh hammer = render::Transformed(render::MakeBox({0.02, 0.25, 0.02}),
                                                    internal::Translation({0, -0.125, 0}));
  // The head: the face block x in [-0.05, 0], 3 cm square; the peen block x in [0, 0.04], 3 cm
  // high but 0.6 cm thick (its end a thin edge).
  render::Append(&hammer, render::Transformed(render::MakeBox({0.05, 0.03, 0.03}),
                                              internal::Translation({-0.025, 0.015, 0})));
  render::Append(&hammer, render::Transformed(render::MakeBox({0.04, 0.03, 0.006}),
                                              internal::Translation({0.02, 0.015, 0})));
  const internal::HeldTool held = internal::MeshTool(hammer, true);
  const Eigen::Vector3d tip = held.tool_from_tip.translation;
  // Exact geometry up to float rounding of the mesh (1e-6 m).
  EXPECT_NEAR(tip.x(), -0.05, 1e-6);
  EXPECT_NEAR(tip.y(), 0.015, 1e-6);
  EXPECT_NEAR(tip.z(), 0.0, 1e-6);
  EXPECT_NEAR(held.end_radius_m, std::hypot(0.015, 0.015), 1e-6);
  ASSERT_EQ(held.other_tips.size(), 1u);
  EXPECT_NEAR(held.other_tips[0].in_tool.x(), 0.04, 1e-6);
  EXPECT_NEAR(held.other_tips[0].in_tool.y(), 0.015, 1e-6);
  EXPECT_NEAR(held.other_tips[0].end_radius_m, std::hypot(0.015, 0.003), 1e-6);
  // The tip frame's z stays along the handle, out of the head (+y here).
  EXPECT_NEAR(held.tool_from_tip.RotationMatrix().col(2).y(), 1.0, 1e-9);
  // Both ends are in the tip part: some of its vertices lie at each end.
  bool face = false, peen = false;
  for (const Eigen::Vector3f& p : held.tip_part.positions) {
    face = face || p.x() < -0.049f;
    peen = peen || p.x() > 0.039f;
  }
  EXPECT_TRUE(face);
  EXPECT_TRUE(peen);
  // A tool with one tip has no other tips.
  EXPECT_TRUE(internal::MeshTool(render::MakeBox({0.2, 0.03, 0.02}), false).other_tips.empty());
}

TEST(SynthMotionTip, DemonstrationsMoveTheTipInAPlaneWithoutAHandPose) {
  TempDir tmp;
  const fs::path out = tmp.path() / "demo";
  MotionTipOptions options = SmallMotion("screwdriver", 4);
  options.count = 1;
  options.demonstrations = 1;
  options.frames = 30;
  WriteMotionTipDataset(options, out);
  const dataset::Dataset data = dataset::Dataset::Open(out);
  const dataset::Truth truth = dataset::ReadTruth(out / "truth.json");
  const camera::PinholeCamera& camera = data.MonoCalibrationOf("camera");
  EXPECT_TRUE(truth.HandFromTip("s000").has_value());
  EXPECT_FALSE(truth.HandFromTip("d000").has_value()) << "a demonstrator's grasp has no truth";
  std::vector<Eigen::Vector3d> tips, axes;
  for (const dataset::Frame& frame : data.manifest().frames) {
    EXPECT_EQ(frame.demonstration, frame.grasp == "d000");
    EXPECT_EQ(frame.has_hand_pose, !frame.demonstration);
    if (!frame.demonstration) continue;
    const dataset::TruthFrame* t = truth.FindFrame(frame.id);
    ASSERT_NE(t, nullptr);
    EXPECT_LT((camera.Project(*t->tip_in_camera) - t->tip_px.at("image")).norm(), 0.01);
    tips.push_back(*t->tip_in_camera);
    axes.push_back(*t->axis_in_camera);
  }
  ASSERT_EQ(tips.size(), 30u);
  // The tip stays in one plane: the smallest singular value of the centred positions is the
  // plane's RMS residual; 1e-6 m is far below the strokes' centimetres and above the truth's
  // 17-digit rounding.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : tips) mean += p / static_cast<double>(tips.size());
  Eigen::MatrixXd centred(3, static_cast<Eigen::Index>(tips.size()));
  for (std::size_t i = 0; i < tips.size(); ++i)
    centred.col(static_cast<Eigen::Index>(i)) = tips[i] - mean;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(centred, Eigen::ComputeFullU);
  const Eigen::Vector3d s = svd.singularValues() / std::sqrt(static_cast<double>(tips.size()));
  EXPECT_LT(s(2), 1e-6);
  EXPECT_GT(s(1), 0.005) << "the strokes span the plane in two directions";
  // The tool turns about the plane's normal only: its axis keeps its angle to the normal (1e-9:
  // rotations composed in double precision); and it does turn (the waving of the first second).
  const Eigen::Vector3d normal = svd.matrixU().col(2);
  double turned = 0.0;
  for (const Eigen::Vector3d& a : axes) {
    EXPECT_NEAR(a.dot(normal), axes[0].dot(normal), 1e-9);
    turned = std::max(turned, std::acos(std::clamp(a.dot(axes[0]), -1.0, 1.0)));
  }
  EXPECT_GT(turned, 10.0 * M_PI / 180.0);
  dataset::ValidateOptions validate;
  validate.progress = false;
  EXPECT_TRUE(dataset::ValidateDataset(out, validate).ok());
}

TEST(SynthMotionTip, SameSeedSameBytes) {
  TempDir tmp;
  WriteMotionTipDataset(SmallMotion("file", 9), tmp.path() / "a");
  WriteMotionTipDataset(SmallMotion("file", 9), tmp.path() / "b");
  EXPECT_GT(testing::ExpectSameFiles(tmp.path() / "a", tmp.path() / "b"), 4);
}

TEST(SynthMotionTip, BadOptions) {
  TempDir tmp;
  for (const auto& [edit, flag] :
       std::vector<std::pair<std::function<void(MotionTipOptions&)>, std::string>>{
           {[](MotionTipOptions& o) { o.tool = "chainsaw"; }, "--tool"},
           {[](MotionTipOptions& o) { o.frames = 1; }, "--frames"},
           {[](MotionTipOptions& o) { o.fps = 0; }, "--fps"},
           {[](MotionTipOptions& o) { o.rotation_amplitude_deg = 120; },
            "--rotation-amplitude-deg"},
           {[](MotionTipOptions& o) { o.count = 0; }, "--count"},
           {[](MotionTipOptions& o) { o.demonstrations = -1; }, "--demonstrations"},
           {[](MotionTipOptions& o) {
              o.image_format = "jpg";
              o.jpeg_quality = 0;
            },
            "--jpeg-quality"}}) {
    MotionTipOptions o = SmallMotion("drill", 1);
    edit(o);
    try {
      WriteMotionTipDataset(o, tmp.path() / "x");
      ADD_FAILURE() << flag;
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(flag));
    }
  }
  EXPECT_FALSE(fs::exists(tmp.path() / "x"));
}

}  // namespace
}  // namespace toolframe::synth
