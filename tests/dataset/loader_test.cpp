#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/test_util.h"
#include "toolframe/core/error.h"
#include "toolframe/dataset/cloud.h"
#include "toolframe/dataset/dataset.h"
#include "toolframe/dataset/images.h"
#include "toolframe/dataset/truth.h"
#include "toolframe/dataset/validate.h"

namespace toolframe::dataset {
namespace {
using toolframe::testing::CopyTree;
using toolframe::testing::ReadJson;
using toolframe::testing::SamplesDir;
using toolframe::testing::SourceDir;
using toolframe::testing::TempDir;
using toolframe::testing::WriteJson;
using toolframe::testing::WriteText;

ValidateOptions Quiet() {
  ValidateOptions o;
  o.progress = false;
  return o;
}

std::string Problems(const ValidationReport& report) {
  std::string s;
  for (const Problem& p : report.problems) s += p.ToString() + "\n";
  return s;
}

// Every contract sample made outside the project must be accepted and fully validated.
TEST(Samples, EveryContractSampleValidates) {
  for (const char* name : {"stereo-tsukuba", "mono-chessboard", "rgbd-table-mug"}) {
    const ValidationReport report = ValidateDataset(SamplesDir() / name, Quiet());
    EXPECT_TRUE(report.ok()) << name << ":\n" << Problems(report);
    EXPECT_GT(report.files_checked, 0u) << name;
  }
}

TEST(Samples, DefaultDatasetValidatesWithItsTruth) {
  const ValidationReport report =
      ValidateDataset(SourceDir() / "datasets" / "third_party" / "middlebury", Quiet());
  EXPECT_TRUE(report.ok()) << Problems(report);
  EXPECT_TRUE(report.truth_checked);
  EXPECT_EQ(report.frames, 2u);
}

TEST(Loader, StereoSampleLoadsRectifiedPairsAndResolvesTheChain) {
  const Dataset dataset = Dataset::Open(SamplesDir() / "stereo-tsukuba");
  ASSERT_EQ(dataset.size(), 1u);
  const Frame& frame = dataset.frame(0);
  EXPECT_EQ(frame.grasp, "g0");
  EXPECT_EQ(*frame.tool.tip_length_m, 0.07);
  ASSERT_TRUE(frame.target_in_camera);
  // Through the static base_from_camera: camera_from_hand = base_from_camera^-1 * base_from_hand.
  const Eigen::Matrix4d expected =
      dataset.manifest().sensors.at("stereo").base_from_camera->ToMatrix().inverse() *
      frame.base_from_hand->ToMatrix();
  EXPECT_LT((frame.camera_from_hand.ToMatrix() - expected).cwiseAbs().maxCoeff(), 1e-12);

  const StereoSource source(dataset, "stereo");
  const StereoSource::Pair pair = source.Load(frame);
  EXPECT_EQ(pair.left.cols, 384);
  EXPECT_EQ(pair.left.rows, 288);
  // rectified: 1 means the images pass through unchanged.
  const cv::Mat raw = LoadImage(dataset, frame, "left");
  EXPECT_EQ(cv::norm(raw, pair.left, cv::NORM_INF), 0.0);
  EXPECT_NEAR(source.rectified().baseline_m, 0.1, 1e-12);
}

TEST(Loader, MonoSampleResolvesBothPoseForms) {
  const Dataset dataset = Dataset::Open(SamplesDir() / "mono-chessboard");
  ASSERT_EQ(dataset.size(), 2u);
  EXPECT_EQ(dataset.frame(0).timestamp_ns, dataset.frame(1).timestamp_ns);  // equal is allowed
  EXPECT_EQ(dataset.MonoCalibrationOf("camera").width_px, 640);
  const cv::Mat image = LoadImage(dataset, dataset.frame(0), "image");
  EXPECT_EQ(image.cols, 640);
}

TEST(Loader, OrganizedPcdCloudKeepsItsGridAndNaNs) {
  const Dataset dataset = Dataset::Open(SamplesDir() / "rgbd-table-mug");
  const OrganizedCloud cloud = LoadCloud(dataset, dataset.frame(0));
  EXPECT_EQ(cloud.width, 640);
  EXPECT_EQ(cloud.height, 480);
  EXPECT_TRUE(cloud.organized());
  ASSERT_EQ(cloud.points_in_camera.size(), 640u * 480u);
  EXPECT_EQ(cloud.rgb.size(), cloud.points_in_camera.size());
  const std::size_t valid = cloud.valid_points();
  EXPECT_GT(valid, 100000u);      // a real capture: most pixels have a return ...
  EXPECT_LT(valid, 640u * 480u);  // ... and some do not (NaN)
  // The table scene is 0.5-2 m in front of the camera.
  double z_sum = 0;
  for (const Eigen::Vector3f& p : cloud.points_in_camera) {
    if (p.allFinite()) z_sum += p.z();
  }
  EXPECT_GT(z_sum / static_cast<double>(valid), 0.5);
  EXPECT_LT(z_sum / static_cast<double>(valid), 2.0);
}

TEST(Loader, DepthPngBackProjectsThroughTheIntrinsics) {
  TempDir tmp;
  std::filesystem::create_directories(tmp.path() / "depth");
  cv::Mat depth(4, 6, CV_16UC1, cv::Scalar(1500));  // 1.5 m at depth_scale_m 0.001
  depth.at<std::uint16_t>(2, 3) = 0;                // no return
  ASSERT_TRUE(cv::imwrite((tmp.path() / "depth" / "0.png").string(), depth));
  WriteText(tmp.path() / "dataset.json", R"({
    "format": "toolframe.dataset/1", "name": "d",
    "sensors": {"rgbd": {"type": "rgbd", "depth_scale_m": 0.001,
                         "intrinsics": {"width": 6, "height": 4, "fx": 10, "fy": 20, "cx": 2.5, "cy": 1.5}}},
    "frames": [{"id": "0", "timestamp_ns": 0, "sensor": "rgbd", "files": {"depth": "depth/0.png"},
                "camera_from_hand": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]})");
  const Dataset dataset = Dataset::Open(tmp.path());
  const OrganizedCloud cloud = LoadCloud(dataset, dataset.frame(0));
  ASSERT_EQ(cloud.points_in_camera.size(), 24u);
  // Pixel (u=0, v=0): x = (0 - 2.5) / 10 * 1.5, y = (0 - 1.5) / 20 * 1.5. 1e-6: float storage.
  EXPECT_NEAR(cloud.points_in_camera[0].x(), -0.375, 1e-6);
  EXPECT_NEAR(cloud.points_in_camera[0].y(), -0.1125, 1e-6);
  EXPECT_NEAR(cloud.points_in_camera[0].z(), 1.5, 1e-6);
  EXPECT_FALSE(cloud.points_in_camera[2 * 6 + 3].allFinite());
  EXPECT_EQ(cloud.valid_points(), 23u);
  EXPECT_TRUE(ValidateDataset(tmp.path(), Quiet()).ok());
}

TEST(PcdHeader, ParsesAndChecksAgainstTheData) {
  const std::string header =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH "
      "2\nHEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA binary\n";
  const std::string data(24, '\0');
  const PcdHeader h = ParsePcdHeader(header + data, "c.pcd");
  EXPECT_EQ(h.width, 2);
  EXPECT_EQ(h.point_step(), 12u);
  EXPECT_EQ(h.data_offset, header.size());

  auto reason = [](const std::string& bytes) -> std::string {
    try {
      ParsePcdHeader(bytes, "c.pcd");
    } catch (const InputError& e) {
      return e.reason();
    }
    return "accepted";
  };
  EXPECT_NE(reason("").find("empty"), std::string::npos);
  EXPECT_NE(reason("garbage\n").find("unknown PCD header keyword"), std::string::npos);
  EXPECT_NE(reason(std::string("\x01\x02\x03\n", 4)).find("binary data"), std::string::npos);
  EXPECT_NE(reason(header + data.substr(0, 23)).find("truncated"), std::string::npos);
  EXPECT_NE(reason("FIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nDATA ascii\n").find("\"z\""),
            std::string::npos);
  EXPECT_NE(
      reason("FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n").find("different numbers"),
      std::string::npos);
  EXPECT_NE(
      reason("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nPOINTS 3\nDATA ascii\n")
          .find("POINTS"),
      std::string::npos);
  EXPECT_NE(
      reason("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 99999999999\nDATA ascii\n").find("WIDTH"),
      std::string::npos);
  EXPECT_NE(reason("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\n").find("DATA"),
            std::string::npos);
}

TEST(Truth, ParsesAndCrossChecksWithTheManifest) {
  const Dataset dataset = Dataset::Open(SourceDir() / "datasets" / "third_party" / "middlebury");
  const Truth truth = ReadTruth(dataset.truth_path());
  EXPECT_EQ(truth.frames.size(), 2u);
  EXPECT_FALSE(truth.frames[0].tip_visible);
  EXPECT_NO_THROW(CheckTruthAgainst(truth, dataset.manifest(), "truth.json"));
  Truth bad = truth;
  bad.frames[1].id = "nope";
  EXPECT_THROW(CheckTruthAgainst(bad, dataset.manifest(), "truth.json"), InputError);
  bad = truth;
  bad.grasps["g9"] = Rigid3::Identity();
  EXPECT_THROW(CheckTruthAgainst(bad, dataset.manifest(), "truth.json"), InputError);
}

// The other_tips extension (a hammer's other working ends): read per frame and per grasp; a
// visible one without its pixel is an error at its pointer.
TEST(Truth, ReadsTheOtherTipsExtension) {
  const char* good = R"({"format": "toolframe.truth/1",
    "grasps": {"s000": {"hand_from_tip": [1,0,0,0.1, 0,1,0,0, 0,0,1,0, 0,0,0,1],
                        "other_tips_in_hand": [[0.1, 0.08, 0.0]]}},
    "frames": [{"id": "0", "tip_visible": true, "tip_in_camera": [0, 0, 0.5],
                "tip_px": {"image": [320, 240]},
                "other_tips": [{"tip_visible": true, "tip_in_camera": [0.05, 0, 0.5],
                                "tip_px": {"image": [380, 240]}},
                               {"tip_visible": false}]}]})";
  const Truth truth = ParseTruth(nlohmann::json::parse(good), "truth.json");
  ASSERT_EQ(truth.other_tips_in_hand.at("s000").size(), 1u);
  EXPECT_EQ(truth.other_tips_in_hand.at("s000")[0], Eigen::Vector3d(0.1, 0.08, 0.0));
  ASSERT_EQ(truth.frames[0].other_tips.size(), 2u);
  EXPECT_TRUE(truth.frames[0].other_tips[0].tip_visible);
  EXPECT_EQ(truth.frames[0].other_tips[0].tip_px.at("image"), Eigen::Vector2d(380, 240));
  EXPECT_FALSE(truth.frames[0].other_tips[1].tip_visible);
  const char* bad = R"({"format": "toolframe.truth/1",
    "frames": [{"id": "0", "tip_visible": false, "other_tips": [{"tip_visible": true}]}]})";
  try {
    ParseTruth(nlohmann::json::parse(bad), "truth.json");
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/frames/0/other_tips/0"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("tip_px"), std::string::npos) << e.what();
  }
}

TEST(Loader, ValidationCollectsEveryBadFrameInOrder) {
  TempDir tmp;
  CopyTree(SourceDir() / "datasets" / "third_party" / "middlebury", tmp.path() / "d");
  const std::filesystem::path dir = tmp.path() / "d";
  WriteText(dir / "left" / "tsukuba.bmp", "not an image");
  std::filesystem::remove(dir / "right" / "cones.tif");
  const ValidationReport report = ValidateDataset(dir, Quiet());
  ASSERT_EQ(report.problems.size(), 2u) << Problems(report);
  EXPECT_EQ(report.problems[0].pointer, "/frames/0/files/left");
  EXPECT_EQ(report.problems[1].pointer, "/frames/1/files/right");
}

TEST(Loader, ATactileRecordingGivesEveryFrameItsActionOrNone) {
  // Three frames of a 2 x 2 pad: actions on all (valid), on none (valid), or on two of three
  // (the third named: a learner pairs readings with actions frame by frame).
  TempDir tmp;
  nlohmann::json j = nlohmann::json::parse(R"({
    "format": "toolframe.dataset/1", "name": "pads",
    "sensors": {"pad": {"type": "tactile", "layout": {"rows": 2, "cols": 2}, "units": "N"}},
    "frames": [
      {"id": "0", "timestamp_ns": 0, "sensor": "pad", "tactile": {"pad": [1, 2, 3, 4]}, "action": [0.1]},
      {"id": "1", "timestamp_ns": 1, "sensor": "pad", "tactile": {"pad": [1, 2, 3, 4]}, "action": [0.2]},
      {"id": "2", "timestamp_ns": 2, "sensor": "pad", "tactile": {"pad": [1, 2, 3, 4]}, "action": [0.3]}]})");
  WriteJson(tmp.path() / "dataset.json", j);
  EXPECT_TRUE(ValidateDataset(tmp.path(), Quiet()).ok());
  for (auto& f : j["frames"]) f.erase("action");
  WriteJson(tmp.path() / "dataset.json", j);
  EXPECT_TRUE(ValidateDataset(tmp.path(), Quiet()).ok());
  j["frames"][0]["action"] = {0.1};
  j["frames"][1]["action"] = {0.2};
  WriteJson(tmp.path() / "dataset.json", j);
  const ValidationReport report = ValidateDataset(tmp.path(), Quiet());
  ASSERT_EQ(report.problems.size(), 1u) << Problems(report);
  EXPECT_EQ(report.problems[0].pointer, "/frames/2/action");
  EXPECT_NE(report.problems[0].reason.find("every frame's action or none"), std::string::npos);
}

}  // namespace
}  // namespace toolframe::dataset
