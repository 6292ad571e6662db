// `toolframe flap` and `toolframe eval flap` on the embedded flap-demo: outputs, the tool file's
// revolute joint, refusals and error lines.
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

const fs::path kDemo = SourceDir() / "datasets" / "flap-demo";
const std::string kSelfBox = "--self-box=-0.05,-0.05,-0.2,0.05,0.05,0.095";

TEST(FlapCli, WritesRecordsAToolWithARevoluteJointAndEvaluates) {
  TempDir tmp;
  const std::string out = (tmp.path() / "o").string();
  const auto r = RunArgs({"flap", "--dataset", kDemo.string(), "--out", out, kSelfBox, "--json",
                          "--overlays", out + "/overlays"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["usable"], 1);
  EXPECT_EQ(
      toolframe::testing::Lines(toolframe::testing::ReadText(fs::path(out) / "flap.jsonl")).size(),
      20u);
  EXPECT_TRUE(fs::exists(fs::path(out) / "overlays" / "00005.png"));
  const tool::ToolFile tools = tool::ReadToolFile(fs::path(out) / "tool.json");
  ASSERT_EQ(tools.tools.size(), 1u);
  const tool::ToolFrame& t = tools.tools[0];
  EXPECT_EQ(t.provenance.method, "flap");
  EXPECT_TRUE(t.quality.usable);
  ASSERT_EQ(t.joints.size(), 1u);
  EXPECT_EQ(t.joints[0].type, "revolute");
  EXPECT_EQ(t.joints[0].child_frame, "flap");
  ASSERT_TRUE(t.joints[0].range.has_value());
  EXPECT_GT(t.joints[0].range->second - t.joints[0].range->first, 1.5);  // 0..110 degrees seen
  EXPECT_TRUE(t.joints[0].extra.contains("l2_in_parent_m"));
  // The tool file validates and its joint's child frame moves about the axis.
  const auto v = RunArgs({"tool", "validate", out + "/tool.json"});
  EXPECT_EQ(v.code, kExitOk) << v.err;
  const auto e =
      RunArgs({"eval", "flap", "--dataset", kDemo.string(), "--records", out + "/flap.jsonl",
               "--tool", out + "/tool.json", "--json", "--out", out});
  ASSERT_EQ(e.code, kExitOk) << e.err;
  const nlohmann::json ej = nlohmann::json::parse(e.out);
  // 20 frames over 110 degrees: the final axis within the 1 degree and 5 mm.
  EXPECT_LT(ej["final_axis_error_deg"]["max"].get<double>(), 1.0);
  EXPECT_LT(ej["final_axis_point_error_mm"]["max"].get<double>(), 5.0);
  EXPECT_TRUE(fs::exists(fs::path(out) / "eval.json"));
}

TEST(FlapCli, BadOptionsAndInputsExitTwo) {
  TempDir tmp;
  const std::string out = (tmp.path() / "o").string();
  auto r = RunArgs({"flap", "--dataset", kDemo.string(), "--out", out, "--bins", "1"});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("--bins"));
  r = RunArgs({"flap", "--dataset", kDemo.string(), "--out", out, "--self-box=1,2,3"});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("--self-box"));
  r = RunArgs({"flap", "--dataset", kDemo.string(), "--out", out, "--self-mesh",
               (tmp.path() / "no.ply").string()});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("no.ply"));
  r = RunArgs({"flap", "--dataset", (tmp.path() / "none").string(), "--out", out});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("none"));
  // A dataset without rgbd frames.
  r = RunArgs({"flap", "--dataset", (SourceDir() / "datasets" / "stereo-drill-demo").string(),
               "--out", out});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("no frame of an rgbd sensor"));
  // Records of another dataset.
  r = RunArgs({"flap", "--dataset", kDemo.string(), "--out", out, kSelfBox});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  r = RunArgs({"eval", "flap", "--dataset",
               (SourceDir() / "datasets" / "stereo-drill-demo").string(), "--records",
               out + "/flap.jsonl"});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("frame \""));
}

TEST(FlapCli, NoContactMeansAnUnusableToolWithTheReason) {
  TempDir tmp;
  toolframe::testing::CopyTree(kDemo, tmp.path() / "d");
  nlohmann::json m = toolframe::testing::ReadJson(tmp.path() / "d" / "dataset.json");
  for (auto& f : m["frames"]) f.erase("contact_in_camera");
  toolframe::testing::WriteJson(tmp.path() / "d" / "dataset.json", m);
  const std::string out = (tmp.path() / "o").string();
  const auto r =
      RunArgs({"flap", "--dataset", (tmp.path() / "d").string(), "--out", out, kSelfBox});
  EXPECT_EQ(r.code, kExitFailed);
  const tool::ToolFile t = tool::ReadToolFile(fs::path(out) / "tool.json");
  EXPECT_FALSE(t.tools[0].quality.usable);
  EXPECT_THAT(t.tools[0].quality.reason, HasSubstr("contact_in_camera"));
}

}  // namespace
}  // namespace toolframe::cli
