// `toolframe motion-tip` and `toolframe eval motion-tip`: outputs, refusals and error lines.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "cli/run_cli.h"
#include "common/test_util.h"
#include "toolframe/cli/app.h"
#include "toolframe/tool/tool_file.h"

namespace toolframe::cli {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::RunArgs;
using toolframe::testing::SourceDir;
using toolframe::testing::TempDir;

const fs::path kDemo = SourceDir() / "datasets" / "motion-drill-demo";

TEST(MotionTipCli, WritesDetectionsAToolPerGraspAndEvaluates) {
  TempDir tmp;
  const std::string out = (tmp.path() / "o").string();
  const auto r = RunArgs({"motion-tip", "--dataset", kDemo.string(), "--out", out, "--json"});
  // Usable or refused, both are answers; a refusal must say why.
  ASSERT_TRUE(r.code == kExitOk || r.code == kExitFailed) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], 36);
  EXPECT_EQ(
      toolframe::testing::Lines(toolframe::testing::ReadText(fs::path(out) / "detections.jsonl"))
          .size(),
      36u);
  const tool::ToolFile tools = tool::ReadToolFile(fs::path(out) / "tool.json");
  ASSERT_EQ(tools.tools.size(), 1u);
  EXPECT_EQ(tools.tools[0].provenance.method, "motion-tip");
  EXPECT_EQ(tools.tools[0].quality.usable, r.code == kExitOk);
  if (!tools.tools[0].quality.usable) {
    EXPECT_FALSE(tools.tools[0].quality.reason.empty());
  }
  const auto e = RunArgs({"eval", "motion-tip", "--dataset", kDemo.string(), "--detections",
                          out + "/detections.jsonl", "--tool", out + "/tool.json", "--json"});
  ASSERT_EQ(e.code, kExitOk) << e.err;
  EXPECT_EQ(nlohmann::json::parse(e.out)["robot"]["visible_frames"], 36);
}

TEST(MotionTipCli, RefusesTooFewViewsAndAHandThatNeverTurns) {
  TempDir tmp;
  const std::string out = (tmp.path() / "o").string();
  auto r = RunArgs(
      {"motion-tip", "--dataset", kDemo.string(), "--out", out, "--min-observations", "100"});
  EXPECT_EQ(r.code, kExitFailed);
  tool::ToolFile t = tool::ReadToolFile(fs::path(out) / "tool.json");
  EXPECT_FALSE(t.tools[0].quality.usable);
  EXPECT_THAT(t.tools[0].quality.reason, HasSubstr("100"));
  // Every frame with the first frame's kinematics: the tool never turns.
  toolframe::testing::CopyTree(kDemo, tmp.path() / "still");
  nlohmann::json m = toolframe::testing::ReadJson(tmp.path() / "still" / "dataset.json");
  for (auto& f : m["frames"]) f["camera_from_hand"] = m["frames"][0]["camera_from_hand"];
  toolframe::testing::WriteJson(tmp.path() / "still" / "dataset.json", m);
  fs::remove(tmp.path() / "still" / "truth.json");
  r = RunArgs({"motion-tip", "--dataset", (tmp.path() / "still").string(), "--out", out});
  EXPECT_EQ(r.code, kExitFailed);
  t = tool::ReadToolFile(fs::path(out) / "tool.json");
  EXPECT_FALSE(t.tools[0].quality.usable);
  EXPECT_THAT(t.tools[0].quality.reason, HasSubstr("not observable"));
}

TEST(MotionTipCli, AFrameOfAnotherSizeIsAFailedRecord) {
  TempDir tmp;
  toolframe::testing::CopyTree(kDemo, tmp.path() / "d");
  const fs::path image = tmp.path() / "d" / "images" / "00010.jpg";
  cv::Mat small;
  cv::resize(cv::imread(image.string()), small, cv::Size(320, 240));
  cv::imwrite(image.string(), small);
  const std::string out = (tmp.path() / "o").string();
  const auto r =
      RunArgs({"motion-tip", "--dataset", (tmp.path() / "d").string(), "--out", out, "--json"});
  ASSERT_TRUE(r.code == kExitOk || r.code == kExitFailed) << r.err;
  const auto lines =
      toolframe::testing::Lines(toolframe::testing::ReadText(fs::path(out) / "detections.jsonl"));
  ASSERT_EQ(lines.size(), 36u);
  const nlohmann::json f10 = nlohmann::json::parse(lines[10]);
  EXPECT_EQ(f10["status"], "failed");
  EXPECT_THAT(f10["reason"].get<std::string>(),
              HasSubstr("/frames/10/files/image: image is 320x240"));
  EXPECT_EQ(nlohmann::json::parse(lines[20])["status"], "found");
}

TEST(MotionTipCli, BadOptionsExitTwo) {
  TempDir tmp;
  const std::string out = (tmp.path() / "o").string();
  auto r = RunArgs({"motion-tip", "--dataset", kDemo.string(), "--out", out, "--scales", "0"});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("--scales"));
  r = RunArgs({"motion-tip", "--dataset", kDemo.string(), "--out", out, "--mixing", "1.5"});
  EXPECT_EQ(r.code, kExitBadInput);
  r = RunArgs({"motion-tip", "--dataset", kDemo.string(), "--out", out, "--axis-extend-px", "-1"});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("--axis-extend-px"));
  r = RunArgs(
      {"motion-tip", "--dataset", kDemo.string(), "--out", out, "--axis-min-anisotropy", "0.5"});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("--axis-min-anisotropy"));
  r = RunArgs({"motion-tip", "--dataset", kDemo.string(), "--out", out, "--axis-ridge-grey", "-2"});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("--axis-ridge-grey"));
  r = RunArgs({"motion-tip", "--dataset", kDemo.string(), "--out", out, "--end-min-ratio", "-1"});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("--end-min-ratio"));
  r = RunArgs({"motion-tip", "--dataset", kDemo.string(), "--out", out, "--end-max-offset", "0"});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("--end-max-offset"));
  EXPECT_FALSE(fs::exists(fs::path(out) / "tool.json"));
  r = RunArgs({"motion-tip", "--dataset", (tmp.path() / "none").string(), "--out", out});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("none"));
}

TEST(MotionTipCli, TrackWritesATrackPerFrameOfAUsableGrasp) {
  TempDir tmp;
  const std::string out = (tmp.path() / "o").string();
  // A fixed detection noise makes the demo's grasp usable (EM refuses it), so there is a tip to
  // track; the tracking itself is measured in tests/motion_tip/tracker_test.cpp.
  const auto r = RunArgs({"motion-tip", "--dataset", kDemo.string(), "--out", out, "--track",
                          "--sigma-t-px", "5", "--mixing", "0.5"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  const auto lines =
      toolframe::testing::Lines(toolframe::testing::ReadText(fs::path(out) / "tracks.jsonl"));
  ASSERT_EQ(lines.size(), 36u);
  const nlohmann::json first = nlohmann::json::parse(lines[0]);
  EXPECT_EQ(first["format"], "toolframe.motion-tip-track/1");
  EXPECT_TRUE(first["tracked"].get<bool>());
  EXPECT_EQ(first["tip_visual_in_hand_m"].size(), 3u);
  const auto e = RunArgs({"eval", "motion-tip", "--dataset", kDemo.string(), "--detections",
                          out + "/detections.jsonl", "--tracks", out + "/tracks.jsonl", "--json"});
  ASSERT_EQ(e.code, kExitOk) << e.err;
  EXPECT_EQ(nlohmann::json::parse(e.out)["tracks"]["visible_frames"], 36);
  toolframe::testing::WriteText(tmp.path() / "bad.jsonl",
                                "{\"frame\": \"00000\", \"tracked\": true}\n");
  const auto b =
      RunArgs({"eval", "motion-tip", "--dataset", kDemo.string(), "--detections",
               out + "/detections.jsonl", "--tracks", (tmp.path() / "bad.jsonl").string()});
  EXPECT_EQ(b.code, kExitBadInput);
  EXPECT_THAT(b.err, HasSubstr("tracked_px"));
}

TEST(FromVideoCli, WritesAValidDatasetOrNothing) {
  TempDir tmp;
  const fs::path video = tmp.path() / "v.avi";
  {
    // OpenCV's own MJPEG-in-AVI writer (no codec library needed).
    cv::VideoWriter w(video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10,
                      cv::Size(64, 48));
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 5; ++i) {
      cv::Mat f(48, 64, CV_8UC3, cv::Scalar(40, 40, 40));
      cv::circle(f, cv::Point(10 + 8 * i, 24), 5, cv::Scalar(220, 220, 220), cv::FILLED);
      w.write(f);
    }
  }
  const std::string out = (tmp.path() / "d").string();
  auto r =
      RunArgs({"dataset", "from-video", "--video", video.string(), "--out", out, "--every", "2"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_THAT(r.out, HasSubstr("3 frames of 64x48"));
  r = RunArgs({"dataset", "validate", out});
  EXPECT_EQ(r.code, kExitOk) << r.out << r.err;
  const nlohmann::json m = toolframe::testing::ReadJson(fs::path(out) / "dataset.json");
  EXPECT_EQ(m["frames"].size(), 3u);
  EXPECT_TRUE(m["frames"][0]["demonstration"].get<bool>());
  // The folder exists now and is not empty: refused, nothing touched.
  r = RunArgs({"dataset", "from-video", "--video", video.string(), "--out", out});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("not an empty folder"));
  // Not a video.
  toolframe::testing::WriteText(tmp.path() / "x.avi", "not a video");
  r = RunArgs({"dataset", "from-video", "--video", (tmp.path() / "x.avi").string(), "--out",
               (tmp.path() / "e").string()});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_FALSE(fs::exists(tmp.path() / "e"));
  r = RunArgs({"dataset", "from-video", "--video", (tmp.path() / "none.avi").string(), "--out",
               (tmp.path() / "e").string()});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("none.avi"));
}

}  // namespace
}  // namespace toolframe::cli
