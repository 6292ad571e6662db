// `toolframe pivot` handler, in process: pose file and dataset input, the written tool file, the
// exit codes and the one-line errors.
#include "toolframe/cli/pivot_command.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>
#include <sstream>

#include "common/test_util.h"
#include "toolframe/cli/app.h"
#include "toolframe/core/rotation.h"
#include "toolframe/tool/tool_file.h"

namespace toolframe::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using toolframe::testing::Lines;
using toolframe::testing::ReadJson;
using toolframe::testing::ReadText;
using toolframe::testing::TempDir;
using toolframe::testing::WriteJson;
using toolframe::testing::WriteText;

const Eigen::Vector3d kTipInHandM(0.003, -0.002, 0.12);
const Eigen::Vector3d kPivotInBaseM(0.5, 0.1, 0.05);

// Poses of a tool tilted up to 35 deg about the pivot and turned about its axis, with 0.1 mm
// noise on the flange position and, every 10th pose, a 3 cm gross error.
std::vector<Rigid3> Poses(int count, double tilt_scale = 1.0) {
  std::mt19937_64 rng(1234);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 1e-4);
  std::vector<Rigid3> poses;
  for (int i = 0; i < count; ++i) {
    const double theta = tilt_scale * 35.0 * std::numbers::pi / 180.0 * std::sqrt(unit(rng));
    const double phi = 2.0 * std::numbers::pi * unit(rng);
    const Eigen::Matrix3d rotation =
        Eigen::AngleAxisd(theta, Eigen::Vector3d(std::cos(phi), std::sin(phi), 0))
            .toRotationMatrix() *
        RotX(std::numbers::pi) * RotZ(2.0 * std::numbers::pi * unit(rng));
    Eigen::Vector3d translation = kPivotInBaseM - rotation * kTipInHandM;
    translation += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    if (i % 10 == 3) translation.x() += 0.03;
    poses.emplace_back(rotation, translation);
  }
  return poses;
}

// x,y,z (mm), qx,qy,qz,qw rows with a header and a comment.
std::string QuaternionCsvMm(const std::vector<Rigid3>& poses) {
  std::ostringstream text;
  text << "# flange poses, tip on the pivot\nx,y,z,qx,qy,qz,qw\n" << std::setprecision(17);
  for (const Rigid3& pose : poses) {
    const std::array<double, 4> q = QuaternionToXyzw(pose.rotation);
    text << pose.translation.x() * 1e3 << "," << pose.translation.y() * 1e3 << ","
         << pose.translation.z() * 1e3 << "," << q[0] << "," << q[1] << "," << q[2] << "," << q[3]
         << "\n";
  }
  return text.str();
}

json MatrixJson(const Rigid3& pose) {
  json m = json::array();
  const Eigen::Matrix4d matrix = pose.ToMatrix();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m.push_back(matrix(r, c));
  }
  return m;
}

// The default dataset's manifest with its frames replaced by one frame per pose (the files are not
// read: ReadManifest does not touch them).
void WriteDataset(const fs::path& dir, const std::vector<Rigid3>& poses) {
  json manifest =
      ReadJson(toolframe::testing::SourceDir() / "datasets/third_party/middlebury/dataset.json");
  const json frame = manifest["frames"][0];
  manifest["frames"] = json::array();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    json f = frame;
    f["id"] = "p" + std::to_string(i);
    f["timestamp_ns"] = static_cast<std::int64_t>(i) * 1000;
    f["base_from_hand"] = MatrixJson(poses[i]);
    manifest["frames"].push_back(f);
  }
  fs::create_directories(dir);
  WriteJson(dir / "dataset.json", manifest);
}

struct RunOutput {
  int code;
  std::string out;
  std::string err;
};

RunOutput RunWith(const PivotCommandOptions& options) {
  std::ostringstream out, err;
  const int code = RunPivot(options, out, err);
  return {code, out.str(), err.str()};
}

TEST(PivotCommandTest, PoseFileInMillimetresWritesToolFile) {
  TempDir tmp;
  WriteText(tmp.path() / "poses.csv", QuaternionCsvMm(Poses(60)));
  PivotCommandOptions options;
  options.poses_file = (tmp.path() / "poses.csv").string();
  options.pose_units = "mm";
  options.out_dir = (tmp.path() / "out").string();  // created by the command
  options.name = "probe";
  const RunOutput run = RunWith(options);
  ASSERT_EQ(run.code, kExitOk) << run.err;
  EXPECT_EQ(run.err, "");
  EXPECT_NE(run.out.find("54/60 inliers"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("tip_in_hand_mm:   [3.0"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("worst 30."), std::string::npos) << run.out;  // a 3 cm outlier

  const tool::ToolFile file = tool::ReadToolFile(tmp.path() / "out" / "tool.json");
  ASSERT_EQ(file.tools.size(), 1u);
  const tool::ToolFrame& t = file.tools[0];
  EXPECT_EQ(t.name, "probe");
  EXPECT_EQ(t.parent_frame, "hand");
  EXPECT_EQ(t.child_frame, "tool_tip");
  EXPECT_EQ(t.provenance.method, "pivot");
  // 0.1 mm noise over 54 poses: tip error ~0.03 mm; 0.2 mm bound.
  EXPECT_LT((t.parent_from_child.translation - kTipInHandM).norm(), 2e-4);
  EXPECT_EQ(t.parent_from_child.rotation.coeffs(), Eigen::Quaterniond::Identity().coeffs());
  EXPECT_FALSE(t.covariance.has_value());
  EXPECT_TRUE(t.quality.usable);
  EXPECT_EQ(t.quality.views_used, 54);
  EXPECT_EQ(t.quality.views_rejected, 6);
  ASSERT_TRUE(t.quality.residual_rms_m.has_value());
  // RMS of 3-D residuals of 0.1 mm per-axis noise: ~0.17 mm.
  EXPECT_NEAR(*t.quality.residual_rms_m, 1.7e-4, 0.5e-4);
  EXPECT_EQ(t.quality.extra.at("rotation_estimated"), false);
  EXPECT_EQ(t.quality.extra.at("tip_covariance_row_major_m2").size(), 9u);
  EXPECT_GT(t.quality.extra.at("orientation_spread_deg").get<double>(), 15.0);
  EXPECT_TRUE(t.quality.extra.contains("rms_spread_mm"));
  EXPECT_TRUE(t.quality.extra.contains("condition_number"));
  EXPECT_EQ(t.provenance.config.at("pose_units"), "mm");
}

TEST(PivotCommandTest, DatasetInputAndJsonOutputWithHoldout) {
  TempDir tmp;
  WriteDataset(tmp.path() / "ds", Poses(40));
  PivotCommandOptions options;
  options.dataset_dir = (tmp.path() / "ds").string();
  options.out_dir = tmp.path().string();
  options.json = true;
  options.holdout_fraction = 0.25;
  const RunOutput run = RunWith(options);
  ASSERT_EQ(run.code, kExitOk) << run.err;
  const json j = json::parse(run.out);
  EXPECT_EQ(j.at("fitted_poses"), 30);
  EXPECT_EQ(j.at("held_out_poses"), 10);
  EXPECT_EQ(j.at("poses").size(), 40u);
  EXPECT_EQ(j.at("poses")[0].at("locator"), "frame \"p0\"");
  const std::vector<double> tip = j.at("tip_in_hand_m").get<std::vector<double>>();
  // As above: 0.2 mm bound for a ~0.04 mm error.
  EXPECT_LT((Eigen::Vector3d(tip[0], tip[1], tip[2]) - kTipInHandM).norm(), 2e-4);
  EXPECT_TRUE(fs::exists(tmp.path() / "tool.json"));
  const tool::ToolFile file = tool::ReadToolFile(tmp.path() / "tool.json");
  EXPECT_EQ(file.tools[0].provenance.dataset_name, "middlebury-stereo");
  EXPECT_EQ(file.tools[0].quality.extra.at("held_out_poses"), 10);
}

TEST(PivotCommandTest, DatasetFrameWithoutBaseFromHand) {
  TempDir tmp;
  WriteDataset(tmp.path() / "ds", Poses(10));
  json manifest = ReadJson(tmp.path() / "ds" / "dataset.json");
  manifest["frames"][4].erase("base_from_hand");
  WriteJson(tmp.path() / "ds" / "dataset.json", manifest);
  PivotCommandOptions options;
  options.dataset_dir = (tmp.path() / "ds").string();
  options.out_dir = tmp.path().string();
  const RunOutput run = RunWith(options);
  EXPECT_EQ(run.code, kExitBadInput);
  ASSERT_EQ(Lines(run.err).size(), 1u) << run.err;
  EXPECT_NE(run.err.find("dataset.json: /frames/4/base_from_hand: missing"), std::string::npos)
      << run.err;
  EXPECT_NE(run.err.find("frame \"p4\""), std::string::npos) << run.err;
}

TEST(PivotCommandTest, RefusedCalibrationIsExit1AndWritesNothing) {
  TempDir tmp;
  // Tilts up to 3.5 deg only.
  WriteText(tmp.path() / "poses.csv", QuaternionCsvMm(Poses(30, 0.1)));
  PivotCommandOptions options;
  options.poses_file = (tmp.path() / "poses.csv").string();
  options.pose_units = "mm";
  options.out_dir = tmp.path().string();
  const RunOutput run = RunWith(options);
  EXPECT_EQ(run.code, kExitFailed);
  ASSERT_EQ(Lines(run.err).size(), 1u) << run.err;
  EXPECT_EQ(run.err.rfind("error: " + options.poses_file + ": orientations span only", 0), 0u)
      << run.err;
  EXPECT_NE(run.err.find("tilt"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(tmp.path() / "tool.json"));
}

TEST(PivotCommandTest, BadPoseFileIsExit2WithLine) {
  TempDir tmp;
  std::string text = QuaternionCsvMm(Poses(10));
  text += "1,2,3,0,0,0\n";
  WriteText(tmp.path() / "poses.csv", text);
  PivotCommandOptions options;
  options.poses_file = (tmp.path() / "poses.csv").string();
  options.out_dir = tmp.path().string();
  const RunOutput run = RunWith(options);
  EXPECT_EQ(run.code, kExitBadInput);
  EXPECT_EQ(run.err, "error: " + options.poses_file +
                         ": line 13: has 6 columns, but line 3 has 7 (every row must have the "
                         "same)\n");
}

TEST(PivotCommandTest, BadOptionsAreExit2) {
  PivotCommandOptions options;
  options.out_dir = "/tmp";
  RunOutput run = RunWith(options);  // neither --poses nor --dataset
  EXPECT_EQ(run.code, kExitBadInput);
  EXPECT_NE(run.err.find("exactly one of --poses"), std::string::npos) << run.err;
  options.poses_file = "x.csv";
  options.pose_units = "cm";
  run = RunWith(options);
  EXPECT_EQ(run.code, kExitBadInput);
  EXPECT_NE(run.err.find("--units"), std::string::npos) << run.err;
  options.pose_units = "m";
  options.holdout_fraction = 0.9;
  run = RunWith(options);
  EXPECT_EQ(run.code, kExitBadInput);
  EXPECT_NE(run.err.find("holdout_fraction"), std::string::npos) << run.err;
  options.holdout_fraction = 0.0;
  run = RunWith(options);  // x.csv does not exist
  EXPECT_EQ(run.code, kExitBadInput);
  EXPECT_EQ(run.err, "error: x.csv: file does not exist\n");
}

}  // namespace
}  // namespace toolframe::cli
