// The command line in-process: dispatch, help on every level, version, config files, exit codes.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/run_cli.h"
#include "common/test_util.h"
#include "toolframe/cli/app.h"
#include "toolframe/core/version.h"

namespace toolframe::cli {
namespace {
using toolframe::testing::Lines;
using toolframe::testing::SamplesDir;
using toolframe::testing::SourceDir;
using toolframe::testing::TempDir;
using toolframe::testing::WriteText;

using cli::testing::Result;
using cli::testing::RunArgs;

const std::string kDefault = (SourceDir() / "datasets" / "third_party" / "middlebury").string();

TEST(Cli, VersionPrintsTheToolkitVersion) {
  const Result r = RunArgs({"--version"});
  EXPECT_EQ(r.code, kExitOk);
  EXPECT_NE(r.out.find(std::string(ToolkitVersion())), std::string::npos);
}

TEST(Cli, HelpOnEveryLevelExitsZeroAndNamesTheCommand) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> levels = {
      {{"--help"}, "dataset"},
      {{"dataset", "--help"}, "validate"},
      {{"dataset", "validate", "--help"}, "--no-decode"},
      {{"dataset", "info", "--help"}, "--json"},
      {{"tool", "--help"}, "show"},
      {{"tool", "validate", "--help"}, "file"},
      {{"tool", "show", "--help"}, "file"},
      {{"export", "--help"}, "--list-formats"},
      {{"import", "--help"}, "--tool-name"},
      {{"pivot", "--help"}, "--min-spread-deg"},
      {{"synth", "--help"}, "flap-depth"},
      {{"synth", "stereo-tip", "--help"}, "--negatives"},
  };
  for (const auto& [args, expected] : levels) {
    const Result r = RunArgs(args);
    EXPECT_EQ(r.code, kExitOk) << args.front();
    EXPECT_NE(r.out.find(expected), std::string::npos) << r.out;
    EXPECT_TRUE(r.err.empty()) << r.err;
  }
}

TEST(Cli, BadUsageExitsTwoWithOneLineAndAHint) {
  for (const std::vector<std::string>& args :
       std::vector<std::vector<std::string>>{{},
                                             {"frobnicate"},
                                             {"dataset"},
                                             {"dataset", "validate"},
                                             {"dataset", "validate", kDefault, "--threads", "x"},
                                             {"dataset", "validate", kDefault, "--threads", "-3"},
                                             {"dataset", "info", kDefault, "--bogus"}}) {
    const Result r = RunArgs(args);
    EXPECT_EQ(r.code, kExitBadInput) << (args.empty() ? "(none)" : args.back());
    ASSERT_FALSE(Lines(r.err).empty());
    EXPECT_EQ(Lines(r.err).front().rfind("error: ", 0), 0u) << r.err;
  }
}

TEST(Cli, ValidateTheDefaultDataset) {
  const Result r = RunArgs({"dataset", "validate", kDefault});
  EXPECT_EQ(r.code, kExitOk) << r.err;
  EXPECT_NE(r.out.find("valid"), std::string::npos);
  EXPECT_NE(r.out.find("2 frames, 4 files decoded"), std::string::npos) << r.out;
  EXPECT_TRUE(r.err.empty()) << r.err;
}

TEST(Cli, ValidateJsonReport) {
  const Result r = RunArgs({"dataset", "validate", kDefault, "--json", "--threads", "1"});
  EXPECT_EQ(r.code, kExitOk) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["valid"].get<bool>());
  EXPECT_EQ(j["frames"], 2);
  EXPECT_EQ(j["files_checked"], 4);
  EXPECT_TRUE(j["problems"].empty());
}

TEST(Cli, InfoSummarisesSensorsFramesAndTruth) {
  const Result r = RunArgs({"dataset", "info", kDefault, "--json"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["name"], "middlebury-stereo");
  EXPECT_EQ(j["frames"], 2);
  EXPECT_EQ(j["sensors"]["tsukuba"]["width_px"], 384);
  EXPECT_EQ(j["sensors"]["cones"]["height_px"], 375);
  EXPECT_TRUE(j["truth"].get<bool>());
  const Result text = RunArgs({"dataset", "info", kDefault});
  EXPECT_NE(text.out.find("tsukuba: stereo, 1 frames, 384x288 px"), std::string::npos) << text.out;
}

TEST(Cli, ConfigFileUsesTheFlagNames) {
  TempDir tmp;
  WriteText(tmp.path() / "run.toml", "[dataset.validate]\njson = true\nthreads = 1\n");
  const Result r =
      RunArgs({"--config", (tmp.path() / "run.toml").string(), "dataset", "validate", kDefault});
  EXPECT_EQ(r.code, kExitOk) << r.err;
  EXPECT_TRUE(nlohmann::json::accept(r.out));  // --json came from the file

  WriteText(tmp.path() / "bad.toml", "[dataset.validate]\nthreads = many\n");
  EXPECT_EQ(
      RunArgs({"--config", (tmp.path() / "bad.toml").string(), "dataset", "validate", kDefault})
          .code,
      kExitBadInput);
  EXPECT_EQ(
      RunArgs({"--config", (tmp.path() / "missing.toml").string(), "dataset", "validate", kDefault})
          .code,
      kExitBadInput);
}

TEST(Cli, ToolValidateAndShowAcceptTheSamples) {
  for (const char* name : {"tool-single.json", "tool-array.json", "tool-articulated.json"}) {
    const std::string path = (SamplesDir() / name).string();
    const Result r = RunArgs({"tool", "validate", path});
    EXPECT_EQ(r.code, kExitOk) << name << r.err;
    EXPECT_NE(r.out.find("valid"), std::string::npos);
    const Result shown = RunArgs({"tool", "show", path});
    EXPECT_EQ(shown.code, kExitOk) << name << shown.err;
    EXPECT_TRUE(nlohmann::json::accept(shown.out)) << name;
  }
  const Result array = RunArgs({"tool", "validate", (SamplesDir() / "tool-array.json").string()});
  EXPECT_NE(array.out.find("NOT usable"), std::string::npos) << array.out;
}

}  // namespace
}  // namespace toolframe::cli
