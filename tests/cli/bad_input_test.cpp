// Bad input, tried on purpose: each malformed dataset or tool file must give exit code 2 and
// exactly one line on stderr naming the file, the field (JSON pointer or locator) and the reason.
// Never a crash.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "common/test_util.h"
#include "toolframe/cli/app.h"

namespace toolframe::cli {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using toolframe::testing::CopyTree;
using toolframe::testing::Lines;
using toolframe::testing::ReadJson;
using toolframe::testing::ReadText;
using toolframe::testing::SamplesDir;
using toolframe::testing::TempDir;
using toolframe::testing::WriteJson;
using toolframe::testing::WriteText;

struct Case {
  std::string name;
  std::string sample;                                 // contract sample to start from
  std::function<void(const fs::path& dir)> break_it;  // the malformation
  std::string file;                                   // file the message must name (suffix)
  std::string pointer;                                // the locator it must name ("" = none)
  std::string reason;                                 // a part of the reason
  std::size_t lines = 1;                              // problems expected (each its own line)
};

void EditManifest(const fs::path& dir, const std::function<void(json&)>& edit) {
  json j = ReadJson(dir / "dataset.json");
  edit(j);
  WriteJson(dir / "dataset.json", j);
}

void Truncate(const fs::path& path, double keep) {
  const std::string data = ReadText(path);
  WriteText(path,
            data.substr(0, static_cast<std::size_t>(static_cast<double>(data.size()) * keep)));
}

std::vector<Case> Cases() {
  const std::string S = "stereo-tsukuba", M = "mono-chessboard", D = "rgbd-table-mug";
  const std::string manifest = "dataset.json";
  auto edit = [](std::function<void(json&)> f) {
    return [f](const fs::path& d) { EditManifest(d, f); };
  };
  return {
      {"broken JSON", S, [](const fs::path& d) { Truncate(d / "dataset.json", 0.5); }, manifest, "",
       "invalid JSON"},
      {"0-byte manifest", S, [](const fs::path& d) { WriteText(d / "dataset.json", ""); }, manifest,
       "", "empty"},
      {"100 MB manifest", S,
       [](const fs::path& d) {
         std::ofstream out(d / "dataset.json", std::ios::binary | std::ios::trunc);
         const std::string block(1 << 20, ' ');
         for (int i = 0; i < 100; ++i) out << block;
       },
       manifest, "", "limit"},
      {"no manifest", S, [](const fs::path& d) { fs::remove(d / "dataset.json"); }, manifest, "",
       "does not exist"},
      {"duplicate key", S,
       [](const fs::path& d) {
         std::string text = ReadText(d / "dataset.json");
         text.replace(text.find("\"name\""), 6, "\"format\": \"x\", \"name\"");
         WriteText(d / "dataset.json", text);
       },
       manifest, "", "duplicate key \"format\""},
      {"number overflow", S,
       [](const fs::path& d) {
         std::string text = ReadText(d / "dataset.json");
         text.replace(text.find("0.35"), 4, "1e999");
         WriteText(d / "dataset.json", text);
       },
       manifest, "", "overflow"},
      {"missing format", S, edit([](json& j) { j.erase("format"); }), manifest, "/format",
       "missing"},
      {"mistyped timestamp", S, edit([](json& j) { j["frames"][0]["timestamp_ns"] = "0"; }),
       manifest, "/frames/0/timestamp_ns", "integer"},
      {"missing files", S, edit([](json& j) { j["frames"][0].erase("files"); }), manifest,
       "/frames/0/files", "missing"},
      {"non-rigid matrix", S, edit([](json& j) { j["frames"][0]["base_from_hand"][0] = 2.0; }),
       manifest, "/frames/0/base_from_hand", "orthonormal"},
      {"NaN-like matrix entry", S,
       edit([](json& j) { j["frames"][0]["base_from_hand"][5] = nullptr; }), manifest,
       "/frames/0/base_from_hand/5", "number"},
      {"absolute path", S, edit([](json& j) { j["frames"][0]["files"]["left"] = "/etc/hostname"; }),
       manifest, "/frames/0/files/left", "absolute"},
      {"escaping path", S, edit([](json& j) { j["frames"][0]["files"]["left"] = "../../x.bmp"; }),
       manifest, "/frames/0/files/left", "escapes"},
      {"symlink out of the dataset", S,
       [](const fs::path& d) {
         fs::remove(d / "left" / "0000.bmp");
         fs::create_symlink("/etc/hostname", d / "left" / "0000.bmp");
       },
       manifest, "/frames/0/files/left", "outside the dataset"},
      {"missing image", S, [](const fs::path& d) { fs::remove(d / "right" / "0000.bmp"); },
       manifest, "/frames/0/files/right", "does not exist"},
      {"corrupt image", S,
       [](const fs::path& d) { WriteText(d / "left" / "0000.bmp", "BM garbage"); }, manifest,
       "/frames/0/files/left", "not a decodable image"},
      {"truncated PNG", S,
       [](const fs::path& d) {
         const cv::Mat image = cv::imread((d / "left" / "0000.bmp").string(), cv::IMREAD_UNCHANGED);
         cv::imwrite((d / "left" / "0000.png").string(), image);
         Truncate(d / "left" / "0000.png", 0.6);
         EditManifest(d, [](json& j) { j["frames"][0]["files"]["left"] = "left/0000.png"; });
       },
       manifest, "/frames/0/files/left", "truncated PNG"},
      {"truncated JPEG", M,
       [](const fs::path& d) {
         Truncate(d / "images" / "0000.jpg", 0.7);
         // Both sample frames show the same photo; keep one so that one problem is expected.
         EditManifest(d, [](json& j) { j["frames"].erase(1); });
       },
       manifest, "/frames/0/files/image", "truncated JPEG"},
      {"calibration for another image size", S,
       [](const fs::path& d) {
         std::string yaml = ReadText(d / "calib" / "stereo.yaml");
         yaml.replace(yaml.find("image_width: 384"), 16, "image_width: 640");
         WriteText(d / "calib" / "stereo.yaml", yaml);
       },
       manifest, "/frames/0/files/left", "calibration is for 640x288", 2},  // left and right
      {"duplicate frame ids", S, edit([](json& j) { j["frames"].push_back(j["frames"][0]); }),
       manifest, "/frames/1/id", "duplicate"},
      {"decreasing timestamps", M, edit([](json& j) { j["frames"][1]["timestamp_ns"] = 4; }),
       manifest, "/frames/1/timestamp_ns", "decrease"},
      {"incomplete chain", S,
       edit([](json& j) { j["sensors"]["stereo"].erase("base_from_camera"); }), manifest,
       "/frames/0", "chain is incomplete"},
      {"missing calibration file", S,
       [](const fs::path& d) { fs::remove(d / "calib" / "stereo.yaml"); }, manifest,
       "/sensors/stereo/calibration", "does not exist"},
      {"corrupt calibration", S,
       [](const fs::path& d) { WriteText(d / "calib" / "stereo.yaml", "%YAML:1.0\n[[[\n"); },
       "stereo.yaml", "", ""},
      {"calibration without K1", S,
       [](const fs::path& d) {
         std::string yaml = ReadText(d / "calib" / "stereo.yaml");
         yaml.replace(yaml.find("K1:"), 3, "KX:");
         WriteText(d / "calib" / "stereo.yaml", yaml);
       },
       "stereo.yaml", "K1", ""},
      {"missing PCD", D, [](const fs::path& d) { fs::remove(d / "clouds" / "0000.pcd"); }, manifest,
       "/frames/0/files/cloud", "does not exist"},
      {"truncated PCD", D, [](const fs::path& d) { Truncate(d / "clouds" / "0000.pcd", 0.5); },
       manifest, "/frames/0/files/cloud", "truncated"},
      {"corrupt PCD", D,
       [](const fs::path& d) { WriteText(d / "clouds" / "0000.pcd", "garbage\n\x01\x02"); },
       manifest, "/frames/0/files/cloud", "not a PCD file"},
      {"0-byte PCD", D, [](const fs::path& d) { WriteText(d / "clouds" / "0000.pcd", ""); },
       manifest, "/frames/0/files/cloud", "empty"},
      {"PCD of another size", D,
       edit([](json& j) { j["sensors"]["rgbd"]["intrinsics"]["width"] = 320; }), manifest,
       "/frames/0/files/cloud", "intrinsics are for 320x480"},
      {"unknown sensor type", D, edit([](json& j) { j["sensors"]["rgbd"]["type"] = "lidar"; }),
       manifest, "/sensors/rgbd/type", "unknown sensor type"},
      {"truth names an unknown frame", S,
       [](const fs::path& d) {
         WriteText(
             d / "truth.json",
             R"({"format": "toolframe.truth/1", "frames": [{"id": "9999", "tip_visible": false}]})");
       },
       "truth.json", "/frames/0/id", "not in dataset.json"},
  };
}

TEST(BadInput, EachMalformedDatasetGivesExitTwoAndOneLineNamingFileFieldReason) {
  const std::vector<Case> cases = Cases();
  ASSERT_GE(cases.size(), 20u);
  for (const Case& c : cases) {
    TempDir tmp;
    const fs::path dir = tmp.path() / "d";
    CopyTree(SamplesDir() / c.sample, dir);
    c.break_it(dir);
    std::ostringstream out, err;
    const int code =
        cli::Run({"toolframe", "dataset", "validate", dir.string(), "--no-progress"}, out, err);
    EXPECT_EQ(code, kExitBadInput) << c.name;
    // Decoders may print their own warnings (libpng, libjpeg) directly to the process's stderr; our
    // stream gets exactly one line.
    const std::vector<std::string> lines = Lines(err.str());
    ASSERT_EQ(lines.size(), c.lines) << c.name << ":\n" << err.str();
    const std::string& line = lines[0];
    EXPECT_EQ(line.rfind("error: ", 0), 0u) << c.name << ": " << line;
    EXPECT_NE(line.find(c.file + ": "), std::string::npos) << c.name << ": " << line;
    if (!c.pointer.empty()) {
      EXPECT_NE(line.find(": " + c.pointer + ": "), std::string::npos) << c.name << ": " << line;
    }
    EXPECT_NE(line.find(c.reason), std::string::npos) << c.name << ": " << line;
    EXPECT_TRUE(out.str().empty()) << c.name;  // nothing on stdout: no partial report
  }
}

TEST(BadInput, EachMalformedToolFileGivesExitTwoAndOneLine) {
  const fs::path sample = SamplesDir() / "tool-single.json";
  const std::vector<std::tuple<std::string, std::function<void(json&)>, std::string>> cases = {
      {"missing name", [](json& j) { j.erase("name"); }, "/name"},
      {"non-unit quaternion", [](json& j) { j["parent_from_child"]["quaternion_xyzw"][3] = 0.5; },
       "/parent_from_child/quaternion_xyzw"},
      {"matrix disagrees", [](json& j) { j["parent_from_child"]["translation_m"][0] = 0.5; },
       "/parent_from_child"},
      {"wrong format", [](json& j) { j["format"] = "toolframe.tool/0"; }, "/format"},
  };
  for (const auto& [name, edit, pointer] : cases) {
    TempDir tmp;
    json j = ReadJson(sample);
    edit(j);
    WriteJson(tmp.path() / "tool.json", j);
    std::ostringstream out, err;
    const int code =
        cli::Run({"toolframe", "tool", "validate", (tmp.path() / "tool.json").string()}, out, err);
    EXPECT_EQ(code, kExitBadInput) << name;
    const std::vector<std::string> lines = Lines(err.str());
    ASSERT_EQ(lines.size(), 1u) << name << ":\n" << err.str();
    EXPECT_NE(lines[0].find("tool.json: " + pointer), std::string::npos)
        << name << ": " << lines[0];
  }
}

}  // namespace
}  // namespace toolframe::cli
