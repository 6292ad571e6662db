// `toolframe stereo-tip` and `toolframe eval`: exit codes, outputs and error lines.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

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

const std::string kDemo = (SourceDir() / "datasets" / "stereo-drill-demo").string();

TEST(StereoTipCli, WritesDetectionsAndOneToolPerGrasp) {
  TempDir tmp;
  const std::string out = (tmp.path() / "o").string();
  const auto r = RunArgs({"stereo-tip", "--dataset", kDemo, "--out", out, "--json"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], 20);
  EXPECT_EQ(
      toolframe::testing::Lines(toolframe::testing::ReadText(fs::path(out) / "detections.jsonl"))
          .size(),
      20u);
  const tool::ToolFile tools = tool::ReadToolFile(fs::path(out) / "tool.json");
  ASSERT_EQ(tools.tools.size(), 20u);  // one per grasp, usable or not
  int usable = 0;
  for (const tool::ToolFrame& t : tools.tools) {
    EXPECT_EQ(t.provenance.method, "stereo-tip");
    ASSERT_TRUE(t.grasp.has_value());
    if (t.quality.usable) {
      ++usable;
      EXPECT_EQ(t.quality.views_used, 1);
    } else {
      EXPECT_THAT(t.quality.reason, HasSubstr("no accepted frame"));
    }
  }
  EXPECT_EQ(usable, j["status"]["found"].get<int>());
  // And its evaluation.
  const auto e = RunArgs({"eval", "stereo-tip", "--dataset", kDemo, "--detections",
                          out + "/detections.jsonl", "--tool", out + "/tool.json", "--json"});
  ASSERT_EQ(e.code, kExitOk) << e.err;
  EXPECT_EQ(nlohmann::json::parse(e.out)["frames_visible"], 17);
}

TEST(StereoTipCli, BadOptionsAndInputsExitTwoNamingTheProblem) {
  TempDir tmp;
  const std::string out = (tmp.path() / "o").string();
  auto r = RunArgs({"stereo-tip", "--dataset", kDemo, "--out", out, "--sgbm-block-size", "4"});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("--sgbm-block-size"));
  // Check i's bounds: the lower under 1, the upper over 1.
  r = RunArgs({"stereo-tip", "--dataset", kDemo, "--out", out, "--min-length-fraction", "1.2"});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("--min-length-fraction"));
  r = RunArgs({"stereo-tip", "--dataset", kDemo, "--out", out, "--max-length-fraction", "0.9"});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("--max-length-fraction"));
  r = RunArgs({"stereo-tip", "--dataset", (tmp.path() / "none").string(), "--out", out});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("none"));
  // A mono dataset has no stereo frame.
  r = RunArgs({"stereo-tip", "--dataset", (SourceDir() / "datasets" / "motion-drill-demo").string(),
               "--out", out});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("no frame of a stereo sensor"));
  // Detections of another dataset.
  toolframe::testing::WriteText(
      tmp.path() / "d.jsonl",
      "{\"format\": \"toolframe.stereo-tip-detection/1\", \"frame\": \"x\", "
      "\"grasp\": \"\", \"status\": \"found\", \"reason\": \"\"}\n");
  r = RunArgs({"eval", "stereo-tip", "--dataset", kDemo, "--detections",
               (tmp.path() / "d.jsonl").string()});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("not a frame of the dataset"));
}

TEST(StereoTipCli, NoUsableGraspExitsOne) {
  TempDir tmp;
  // An aspect threshold no bit reaches: every frame "not found".
  const auto r = RunArgs({"stereo-tip", "--dataset", kDemo, "--out", (tmp.path() / "o").string(),
                          "--aspect-threshold", "1000"});
  EXPECT_EQ(r.code, kExitFailed);
  EXPECT_TRUE(fs::exists(tmp.path() / "o" / "tool.json"));  // written, every tool unusable
}

}  // namespace
}  // namespace toolframe::cli
