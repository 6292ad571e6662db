#include "toolframe/camera/calibration_io.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/test_util.h"
#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"

namespace toolframe::camera {
namespace {
namespace fs = std::filesystem;

fs::path DataDir() { return fs::path(TOOLFRAME_SOURCE_DIR) / "tests" / "camera" / "data"; }

using ::toolframe::testing::TempDir;
using ::toolframe::testing::WriteText;

std::string Matrix(const std::string& key, int rows, int cols, const std::string& data,
                   const std::string& dt = "d") {
  return key + ": !!opencv-matrix\n   rows: " + std::to_string(rows) +
         "\n   cols: " + std::to_string(cols) + "\n   dt: " + dt + "\n   data: [ " + data + " ]\n";
}

// The blocks of a valid raw stereo file; a test replaces or removes ("") blocks by key.
std::map<std::string, std::string> RawStereoBlocks() {
  return {
      {"image_width", "image_width: 640\n"},
      {"image_height", "image_height: 480\n"},
      {"K1", Matrix("K1", 3, 3, "600., 0., 320., 0., 600., 240., 0., 0., 1.")},
      {"D1", Matrix("D1", 1, 5, "-0.2, 0.05, 0.001, -0.0005, 0.")},
      {"K2", Matrix("K2", 3, 3, "605., 0., 318., 0., 604., 243., 0., 0., 1.")},
      {"D2", Matrix("D2", 1, 5, "-0.18, 0.04, -0.0008, 0.0006, 0.")},
      {"R", Matrix("R", 3, 3, "1., 0., 0., 0., 1., 0., 0., 0., 1.")},
      {"T", Matrix("T", 3, 1, "-0.1, 0.002, 0.001")},
  };
}

std::string StereoText(const std::map<std::string, std::string>& overrides = {},
                       const std::string& extra = "") {
  std::map<std::string, std::string> blocks = RawStereoBlocks();
  for (const auto& [key, block] : overrides) blocks[key] = block;
  std::string text = "%YAML:1.0\n---\n";
  for (const char* key : {"image_width", "image_height", "K1", "D1", "K2", "D2", "R", "T"}) {
    text += blocks[key];
  }
  return text + extra;
}

std::string MonoText(const std::string& k_block, const std::string& d_block) {
  return "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n" + k_block + d_block;
}

const std::string kGoodK = Matrix("K", 3, 3, "535., 0., 320., 0., 535., 240., 0., 0., 1.");
const std::string kGoodD = Matrix("D", 1, 5, "-0.26, 0.07, 0., 0., 0.");

TEST(CalibrationIo, ReadsTheSampleStereoFile) {
  const StereoCalibration c = ReadStereoCalibration(DataDir() / "stereo-tsukuba.yaml");
  EXPECT_EQ(c.left.width_px, 384);
  EXPECT_EQ(c.left.height_px, 288);
  EXPECT_EQ(c.right.width_px, 384);
  EXPECT_TRUE(c.rectified);
  EXPECT_EQ(c.left.fx_px, 615.0);
  EXPECT_EQ(c.left.cx_px, 191.5);
  EXPECT_EQ(c.right.cy_px, 143.5);
  EXPECT_EQ(c.left.distortion, std::vector<double>(5, 0.0));
  EXPECT_TRUE(c.right_from_left.RotationMatrix().isIdentity(1e-15));
  EXPECT_EQ(c.right_from_left.translation, Eigen::Vector3d(-0.1, 0, 0));
  EXPECT_DOUBLE_EQ(c.baseline_m(), 0.1);
}

TEST(CalibrationIo, ReadsTheSampleMonoFile) {
  const PinholeCamera c = ReadMonoCalibration(DataDir() / "mono-chessboard.yaml");
  EXPECT_EQ(c.width_px, 640);
  EXPECT_EQ(c.height_px, 480);
  EXPECT_EQ(c.fx_px, 535.0);
  EXPECT_EQ(c.fy_px, 535.0);
  EXPECT_EQ(c.cx_px, 320.0);
  EXPECT_EQ(c.cy_px, 240.0);
  EXPECT_EQ(c.distortion, (std::vector<double>{-0.26, 0.07, 0, 0, 0}));
}

TEST(CalibrationIo, MonoRoundTripIsExactForEveryDistortionSize) {
  TempDir dir;
  std::mt19937 rng(99);
  std::uniform_real_distribution<> small(-0.3, 0.3);
  for (std::size_t size : kDistortionSizes) {
    PinholeCamera camera;
    camera.width_px = 1280;
    camera.height_px = 1024;
    camera.fx_px = 1000.0 + small(rng);
    camera.fy_px = 1001.0 + small(rng);
    camera.cx_px = 640.0 + small(rng);
    camera.cy_px = 512.0 + small(rng);
    for (std::size_t i = 0; i < size; ++i) camera.distortion.push_back(small(rng) / 3.0);
    const fs::path path = dir.path() / ("mono" + std::to_string(size) + ".yaml");
    WriteMonoCalibration(path, camera);
    const PinholeCamera back = ReadMonoCalibration(path);
    EXPECT_EQ(back.width_px, camera.width_px);
    EXPECT_EQ(back.height_px, camera.height_px);
    // 17 significant digits are written: doubles come back bit for bit.
    EXPECT_EQ(back.fx_px, camera.fx_px);
    EXPECT_EQ(back.fy_px, camera.fy_px);
    EXPECT_EQ(back.cx_px, camera.cx_px);
    EXPECT_EQ(back.cy_px, camera.cy_px);
    if (size == 0) {
      EXPECT_EQ(back.distortion, std::vector<double>(5, 0.0));  // written as five zeros
    } else {
      EXPECT_EQ(back.distortion, camera.distortion);
    }
  }
}

TEST(CalibrationIo, StereoRoundTripRawAndRectified) {
  TempDir dir;
  StereoCalibration raw = ParseStereoCalibration(StereoText(), "memory");
  raw.right_from_left.rotation =
      Eigen::AngleAxisd(0.04, Eigen::Vector3d(0.1, 1.0, -0.2).normalized());
  raw.right.distortion = {-0.1, 0.02, 1e-4, -2e-4, 0.003, 0.01, -0.002, 0.0005};
  WriteStereoCalibration(dir.path() / "raw.yaml", raw);
  const StereoCalibration raw_back = ReadStereoCalibration(dir.path() / "raw.yaml");
  EXPECT_FALSE(raw_back.rectified);
  EXPECT_EQ(raw_back.left.K(), raw.left.K());
  EXPECT_EQ(raw_back.right.K(), raw.right.K());
  EXPECT_EQ(raw_back.left.distortion, raw.left.distortion);
  EXPECT_EQ(raw_back.right.distortion, raw.right.distortion);
  EXPECT_EQ(raw_back.right_from_left.translation, raw.right_from_left.translation);
  // Quaternion -> written matrix -> quaternion: rounding only.
  EXPECT_LT(RotationAngleBetween(raw_back.right_from_left.rotation, raw.right_from_left.rotation),
            1e-15);

  const StereoCalibration rectified = ReadStereoCalibration(DataDir() / "stereo-tsukuba.yaml");
  WriteStereoCalibration(dir.path() / "rectified.yaml", rectified);
  const std::string text = ReadFileLimited(dir.path() / "rectified.yaml", kMaxCalibrationBytes);
  EXPECT_NE(text.find("rectified: 1"), std::string::npos);
  const StereoCalibration rectified_back = ReadStereoCalibration(dir.path() / "rectified.yaml");
  EXPECT_TRUE(rectified_back.rectified);
  EXPECT_EQ(rectified_back.left.K(), rectified.left.K());
  EXPECT_EQ(rectified_back.right_from_left.translation, rectified.right_from_left.translation);
}

TEST(CalibrationIo, WrittenKeysFollowTheContract) {
  const std::string text = StereoCalibrationToYaml(ParseStereoCalibration(StereoText(), "memory"));
  EXPECT_EQ(text.rfind("%YAML:1.0\n---\n", 0), 0u);
  std::size_t at = 0;
  for (const char* key :
       {"image_width:", "image_height:", "rectified:", "K1:", "D1:", "K2:", "D2:", "R:", "T:"}) {
    const std::size_t found = text.find(std::string("\n") + key, at);
    ASSERT_NE(found, std::string::npos) << key;
    at = found + 1;
  }
  EXPECT_NE(text.find("T: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d"), std::string::npos)
      << text;
}

TEST(CalibrationIo, WritingAnInvalidCalibrationIsAProgrammerError) {
  TempDir dir;
  PinholeCamera camera = ParseMonoCalibration(MonoText(kGoodK, kGoodD), "memory");
  camera.fx_px = -1;
  EXPECT_THROW(WriteMonoCalibration(dir.path() / "bad.yaml", camera), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir.path() / "bad.yaml"));
  StereoCalibration stereo = ParseStereoCalibration(StereoText(), "memory");
  stereo.right_from_left.translation.setZero();
  EXPECT_THROW(StereoCalibrationToYaml(stereo), std::invalid_argument);
  // I/O failure is an InputError naming the path.
  camera.fx_px = 500;
  try {
    WriteMonoCalibration(dir.path() / "no" / "such" / "dir.yaml", camera);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(e.file().find("dir.yaml"), std::string::npos);
  }
}

TEST(CalibrationIo, UnknownKeysAndTransposedVectorsAreAccepted) {
  const StereoCalibration c = ParseStereoCalibration(
      StereoText({{"T", Matrix("T", 1, 3, "-0.1, 0.002, 0.001")},
                  {"D1", Matrix("D1", 5, 1, "-0.2, 0.05, 0.001, -0.0005, 0.", "f")}},
                 "E: !!opencv-matrix\n   rows: 1\n   cols: 1\n   dt: d\n   data: [ 1. ]\n"
                 "rms: 0.21\ncomment: \"any text\"\n"),
      "memory");
  EXPECT_EQ(c.right_from_left.translation, Eigen::Vector3d(-0.1, 0.002, 0.001));
  // A UTF-8 byte order mark and Windows line ends are accepted.
  std::string crlf;
  for (char ch : StereoText()) crlf += ch == '\n' ? std::string("\r\n") : std::string(1, ch);
  EXPECT_EQ(ParseStereoCalibration("\xEF\xBB\xBF" + crlf, "memory").left.K(), c.left.K());
  EXPECT_FLOAT_EQ(static_cast<float>(c.left.distortion[0]), -0.2f);
  // An empty distortion matrix, as cv::FileStorage writes an empty cv::Mat.
  const PinholeCamera m = ParseMonoCalibration(
      MonoText(kGoodK, "D: !!opencv-matrix\n   rows: 0\n   cols: 0\n   dt: u\n   data: []\n"),
      "memory");
  EXPECT_TRUE(m.distortion.empty());
}

// Files cv::FileStorage writes with the extras calibration tools add (strings, comments, nested
// maps, long matrices whose data wraps over lines, n-d matrices, vectors) pass the YAML subset
// checked before parsing.
TEST(CalibrationIo, AcceptsWhatCvFileStorageWritesForCalibrations) {
  const StereoCalibration calibration = ParseStereoCalibration(StereoText(), "memory");
  cv::FileStorage out(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  out << "calibration_time"
      << "Thu Jun 13 10:00:00 2024";
  out.writeComment("written by a calibration tool: flags +fix_aspect_ratio");
  out << "image_width" << 640 << "image_height" << 480;
  const cv::Mat k1 = (cv::Mat_<double>(3, 3) << 600, 0, 320, 0, 600, 240, 0, 0, 1);
  const cv::Mat k2 = (cv::Mat_<double>(3, 3) << 605, 0, 318, 0, 604, 243, 0, 0, 1);
  out << "K1" << k1 << "D1" << cv::Mat(calibration.left.distortion, true).reshape(1, 1);
  out << "K2" << k2 << "D2" << cv::Mat(calibration.right.distortion, true).reshape(1, 1);
  out << "R" << cv::Mat::eye(3, 3, CV_64F);
  out << "T" << (cv::Mat_<double>(3, 1) << -0.1, 0.002, 0.001);
  cv::Mat per_view(1, 60, CV_64F);
  cv::randu(per_view, 0.0, 1.0);
  out << "per_view_reprojection_errors" << per_view;
  const int sizes[] = {4, 5, 2};
  out << "image_points" << cv::Mat(3, sizes, CV_32F, cv::Scalar(1.5f));
  out << "rms" << 0.213 << "board_size" << std::vector<int>{9, 6};
  out << "solver"
      << "{"
      << "iterations" << 30 << "epsilon" << 1e-6 << "}";
  const std::string text = out.releaseAndGetString();
  ASSERT_NE(text.find("data: [ "), std::string::npos);
  const StereoCalibration back = ParseStereoCalibration(text, "memory");
  EXPECT_EQ(back.left.K(), calibration.left.K());
  EXPECT_EQ(back.right_from_left.translation, calibration.right_from_left.translation);
}

struct Malformed {
  const char* what;
  std::string text;
  bool stereo;
  std::string key;          // expected InputError::pointer()
  std::string reason_part;  // expected inside the reason
};

std::string Repeat(const std::string& text, int times) {
  std::string out;
  for (int i = 0; i < times; ++i) out += text;
  return out;
}

std::vector<Malformed> MalformedFiles() {
  const std::string identity = "1., 0., 0., 0., 1., 0., 0., 0., 1.";
  const std::string zero5 = "0., 0., 0., 0., 0.";
  std::vector<Malformed> cases = {
      {"empty file", "", true, "", "empty"},
      {"not YAML", "hello world, this is not a calibration\n", true, "", "%YAML"},
      {"bad YAML header", "%YAML:1.0]]\n---\nimage_width: 640\n", true, "", "%YAML:1.0"},
      {"JSON", "{\"K1\": [1, 2, 3]}", true, "", "%YAML"},
      {"XML",
       "<?xml version=\"1.0\"?>\n<opencv_storage><image_width>640</image_width></opencv_storage>",
       true, "", "%YAML"},
      {"unclosed [", "%YAML:1.0\n---\nimage_width: 640\nK1: [1, 2\n", true, "",
       "line 4: '[' is not closed"},
      {"inconsistent indentation",
       "%YAML:1.0\n---\nimage_width: 640\nK1: !!opencv-matrix\n   rows: 3\n cols: 3\n", true, "",
       "line 6: column 2: expected a key aligned"},
      {"YAML syntax error (from OpenCV)", "%YAML:1.0\n---\nK1:\nimage_width: 640\n", true, "",
       "YAML syntax error at line 4: Incorrect indentation"},
      {"alias", "%YAML:1.0\n---\ns: 0\n*a--\ni", true, "", "line 4: column 1: expected a key"},
      {"binary tag", "%YAML:1.0\n---\nm: !!binary 0, 0.0\n", true, "", "tag '!!binary'"},
      {"stray ]", "%YAML:1.0\na: ]\nR---\n ", true, "", "line 2: column 4: expected a number"},
      {"tab indentation", "%YAML:1.0\n---\nimage_width:\t640\n", true, "", "tab character"},
      {"non-ASCII byte", "%YAML:1.0\n---\n# r\xC3\xA9glage\nimage_width: 640\n", true, "",
       "line 3: byte 0xc3 is not printable ASCII"},
      {"content after ---", "%YAML:1.0\n--- h: 4\nm---\nr", true, "", "one document per file"},
      {"NUL byte", std::string("%YAML:1.0\n---\nimage_width: 6") + '\0' + "40\n", true, "", "NUL"},
      {"second document", "%YAML:1.0\n---\nimage_width: 640\n...\n-\n ", true, "",
       "line 4: column 1: expected a key"},
      {"top level is a list", "%YAML:1.0\n---\n- 1\n- 2\n", true, "", "YAML sequences"},
      {"deep nesting", "%YAML:1.0\n---\nK1: " + Repeat(" [\n", 100000), true, "",
       "nested [ ] or { } are not accepted"},
      {"deep block nesting", "%YAML:1.0\n---\nK1:\n" + std::string(300, ' ') + "a: 1\n", true, "",
       "indented deeper than 256 columns"},
      {"very long line", "%YAML:1.0\n---\ncomment: " + std::string(5000, 'x') + "\n", true, "",
       "longer than"},
      {"missing K1", StereoText({{"K1", ""}}), true, "K1", "missing required key"},
      {"missing T", StereoText({{"T", ""}}), true, "T", "missing required key"},
      {"missing image_width", StereoText({{"image_width", ""}}), true, "image_width", "missing"},
      {"image_width zero", StereoText({{"image_width", "image_width: 0\n"}}), true, "image_width",
       "not in [1"},
      {"image_height negative", StereoText({{"image_height", "image_height: -480\n"}}), true,
       "image_height", "not in [1"},
      {"image_width fractional", StereoText({{"image_width", "image_width: 640.5\n"}}), true,
       "image_width", "integer"},
      {"image_width text", StereoText({{"image_width", "image_width: wide\n"}}), true,
       "image_width", "integer"},
      {"K1 is a scalar", StereoText({{"K1", "K1: 600\n"}}), true, "K1", "!!opencv-matrix"},
      {"K1 without data",
       StereoText({{"K1", "K1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"}}), true, "K1",
       "no 'data'"},
      {"K1 2x3", StereoText({{"K1", Matrix("K1", 2, 3, "600., 0., 320., 0., 600., 240.")}}), true,
       "K1", "3x3"},
      {"K1 data count", StereoText({{"K1", Matrix("K1", 3, 3, "600., 0., 320., 0., 600.")}}), true,
       "K1", "needs 9"},
      {"K1 multi-channel dt",
       StereoText(
           {{"K1", Matrix("K1", 3, 1, "600., 0., 320., 0., 600., 240., 0., 0., 1.", "\"3d\"")}}),
       true, "K1", "dt"},
      {"K1 entry not a number",
       StereoText({{"K1", Matrix("K1", 3, 3, "600., 0., cx, 0., 600., 240., 0., 0., 1.")}}), true,
       "K1", "data[2] is not a number"},
      {"K1 NaN",
       StereoText({{"K1", Matrix("K1", 3, 3, "600., 0., .nan, 0., 600., 240., 0., 0., 1.")}}), true,
       "K1", "entry (0, 2) is not finite"},
      {"K2 infinite focal",
       StereoText({{"K2", Matrix("K2", 3, 3, ".inf, 0., 320., 0., 600., 240., 0., 0., 1.")}}), true,
       "K2", "not finite"},
      {"K1 fx zero",
       StereoText({{"K1", Matrix("K1", 3, 3, "0., 0., 320., 0., 600., 240., 0., 0., 1.")}}), true,
       "K1", "fx"},
      {"K2 fy negative",
       StereoText({{"K2", Matrix("K2", 3, 3, "600., 0., 320., 0., -600., 240., 0., 0., 1.")}}),
       true, "K2", "fy"},
      {"K2 skew",
       StereoText({{"K2", Matrix("K2", 3, 3, "600., 0.5, 320., 0., 600., 240., 0., 0., 1.")}}),
       true, "K2", "skew"},
      {"K1 bottom row",
       StereoText({{"K1", Matrix("K1", 3, 3, "600., 0., 320., 0., 600., 240., 0., 0., 2.")}}), true,
       "K1", "[fx 0 cx; 0 fy cy; 0 0 1]"},
      {"K1 principal point outside",
       StereoText({{"K1", Matrix("K1", 3, 3, "600., 0., 3200., 0., 600., 240., 0., 0., 1.")}}),
       true, "K1", "principal point cx"},
      {"D1 7 entries", StereoText({{"D1", Matrix("D1", 1, 7, "0., 0., 0., 0., 0., 0., 0.")}}), true,
       "D1", "7 distortion coefficients"},
      {"D2 2x3 matrix", StereoText({{"D2", Matrix("D2", 2, 3, "0., 0., 0., 0., 0., 0.")}}), true,
       "D2", "1xN or Nx1"},
      {"R 2x2", StereoText({{"R", Matrix("R", 2, 2, "1., 0., 0., 1.")}}), true, "R", "3x3"},
      {"R scaled",
       StereoText({{"R", Matrix("R", 3, 3, "1.01, 0., 0., 0., 1.01, 0., 0., 0., 1.01")}}), true,
       "R", "orthonormal"},
      {"R reflection",
       StereoText({{"R", Matrix("R", 3, 3, "1., 0., 0., 0., 1., 0., 0., 0., -1.")}}), true, "R",
       "reflection"},
      {"T 1x2", StereoText({{"T", Matrix("T", 1, 2, "-0.1, 0.")}}), true, "T", "3x1 or 1x3"},
      {"T zero", StereoText({{"T", Matrix("T", 3, 1, "0., 0., 0.")}}), true, "T", "zero"},
      {"T in millimetres", StereoText({{"T", Matrix("T", 3, 1, "-100., 2., 1.")}}), true, "T",
       "millimetres"},
      {"T swapped cameras", StereoText({{"T", Matrix("T", 3, 1, "0.1, 0., 0.")}}), true, "T",
       "right camera on the right"},
      {"rectified is 2", StereoText({}, "rectified: 2\n"), true, "rectified", "0 or 1"},
      {"rectified but distorted",
       StereoText({{"R", Matrix("R", 3, 3, identity)}}, "rectified: 1\n"), true, "D1", "rectified"},
      {"rectified but rotated",
       StereoText({{"D1", Matrix("D1", 1, 5, zero5)},
                   {"D2", Matrix("D2", 1, 5, zero5)},
                   {"R", Matrix("R", 3, 3,
                                "0.99995, 0., 0.0099998, 0., 1., 0., -0.0099998, 0., 0.99995")}},
                  "rectified: 1\n"),
       true, "R", "identity"},
      {"rectified but T off axis",
       StereoText({{"D1", Matrix("D1", 1, 5, zero5)}, {"D2", Matrix("D2", 1, 5, zero5)}},
                  "rectified: 1\n"),
       true, "T", "x axis"},
      {"rectified with different focal lengths",
       StereoText({{"D1", Matrix("D1", 1, 5, zero5)},
                   {"D2", Matrix("D2", 1, 5, zero5)},
                   {"T", Matrix("T", 3, 1, "-0.1, 0., 0.")}},
                  "rectified: 1\n"),
       true, "K2", "must equal the left camera"},
      {"duplicate key", StereoText({}, Matrix("K1", 3, 3, identity)), true, "K1", "twice"},
      {"duplicate matrix field",
       StereoText({{"K1",
                    "K1: !!opencv-matrix\n   rows: 3\n   rows: 3\n   cols: 3\n   dt: d\n"
                    "   data: [ 600., 0., 320., 0., 600., 240., 0., 0., 1. ]\n"}}),
       true, "K1", "'rows' given twice"},
      {"mono missing K", MonoText("", kGoodD), false, "K", "missing required key"},
      {"mono K 2x3", MonoText(Matrix("K", 2, 3, "535., 0., 320., 0., 535., 240."), kGoodD), false,
       "K", "3x3"},
      {"mono D 7 entries", MonoText(kGoodK, Matrix("D", 1, 7, "0., 0., 0., 0., 0., 0., 0.")), false,
       "D", "7 distortion coefficients"},
      {"mono D NaN", MonoText(kGoodK, Matrix("D", 1, 4, "-0.2, .nan, 0., 0.")), false, "D",
       "not finite"},
  };
  return cases;
}

TEST(CalibrationIo, MalformedFilesAreRejectedWithTheKeyAndAOneLineReason) {
  TempDir dir;
  int index = 0;
  for (const Malformed& c : MalformedFiles()) {
    const fs::path path = dir.path() / ("case" + std::to_string(index++) + ".yaml");
    WriteText(path, c.text);
    try {
      if (c.stereo) {
        ReadStereoCalibration(path);
      } else {
        ReadMonoCalibration(path);
      }
      ADD_FAILURE() << c.what << ": accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), path.string()) << c.what;
      EXPECT_EQ(e.pointer(), c.key) << c.what << ": " << e.what();
      EXPECT_NE(e.reason().find(c.reason_part), std::string::npos) << c.what << ": " << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << c.what << ": " << e.what();
      EXPECT_EQ(e.reason().find('\n'), std::string::npos) << c.what;
    } catch (const std::exception& e) {
      ADD_FAILURE() << c.what << ": not an InputError: " << e.what();
    }
  }
  EXPECT_GE(index, 10);
}

TEST(CalibrationIo, MissingAndOversizedFilesAreInputErrors) {
  TempDir dir;
  try {
    ReadStereoCalibration(dir.path() / "absent.yaml");
    FAIL() << "accepted a missing file";
  } catch (const InputError& e) {
    EXPECT_EQ(e.pointer(), "");
    EXPECT_NE(e.reason().find("does not exist"), std::string::npos) << e.what();
  }
  // Over the 1 MiB limit: refused before parsing, whatever the content.
  const fs::path big = dir.path() / "big.yaml";
  WriteText(big, StereoText() + "# " + std::string(kMaxCalibrationBytes, 'x') + "\n");
  try {
    ReadStereoCalibration(big);
    FAIL() << "accepted an oversized file";
  } catch (const InputError& e) {
    EXPECT_EQ(e.pointer(), "");
    EXPECT_NE(e.reason().find("limit"), std::string::npos) << e.what();
  }
  try {
    ReadMonoCalibration(dir.path());
    FAIL() << "accepted a directory";
  } catch (const InputError& e) {
    EXPECT_NE(e.reason().find("not a regular file"), std::string::npos) << e.what();
  }
}

// Random byte edits of a valid file: every outcome is a calibration that passes Check() or an
// InputError; never a crash or another exception (cv::Exception in particular). Seeded.
TEST(CalibrationIo, MutatedFilesNeverEscapeAsAnythingButInputError) {
  std::mt19937 rng(31337);
  const std::string base = StereoText({}, "rectified: 0\n");
  const std::string alphabet = "%:-[]{},.0123456789eE+ \n\t!#\"'abcdKDRT_\\";
  int accepted = 0;
  int rejected = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string text = base;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits && !text.empty(); ++e) {
      const std::size_t at = rng() % text.size();
      const char c = alphabet[rng() % alphabet.size()];
      switch (rng() % 4) {
        case 0:
          text.erase(at, 1 + rng() % 8);
          break;
        case 1:
          text.insert(at, 1, c);
          break;
        case 2:
          text[at] = c;
          break;
        default:
          text = text.substr(0, at);  // truncation
          break;
      }
    }
    try {
      const StereoCalibration c = ParseStereoCalibration(text, "mutated");
      EXPECT_FALSE(c.Check()) << text;
      ++accepted;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
      ++rejected;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "escaped: " << e.what() << "\n--- input ---\n" << text;
    }
  }
  std::cout << "[ measured ] mutated files: " << accepted << " accepted, " << rejected
            << " rejected\n";
  EXPECT_GT(rejected, 0);
}

// Line-level edits that keep the text mostly well-formed (deleted, duplicated, re-indented,
// swapped lines; replaced values; inserted keys) reach OpenCV's parser far more often than byte
// edits. This is the generator that found OpenCV's endless loops on mis-indented input. Seeded.
TEST(CalibrationIo, LineMutatedFilesNeverEscapeAsAnythingButInputError) {
  std::mt19937 rng(4711);
  const std::vector<std::string> scalars = {
      "0", "1",    "-1",   "3",   "1e308",           "1e309", "-.inf", ".nan", "d",   "f",
      "x", "\"\"", "''",   "0.5", "2147483648",      "[",     "]",     "[ ]",  "- 1", "{",
      ",", "-",    "[ 1,", "2 ]", "!!opencv-matrix", "\"3d\""};
  const std::vector<std::string> keys = {"rows", "cols", "dt",          "data",      "K1", "D1",
                                         "R",    "T",    "image_width", "rectified", "x"};
  std::vector<std::string> base;
  {
    std::istringstream in(StereoText({}, "rectified: 0\n"));
    for (std::string line; std::getline(in, line);) base.push_back(line);
  }
  int accepted = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::vector<std::string> lines = base;
    const int edits = 1 + static_cast<int>(rng() % 5);
    for (int e = 0; e < edits && lines.size() > 2; ++e) {
      const std::size_t i = 2 + rng() % (lines.size() - 2);
      switch (rng() % 7) {
        case 0:
          lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(i));
          break;
        case 1:
          lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(i), lines[i]);
          break;
        case 2: {
          const std::size_t p = std::min(lines[i].find_first_not_of(' '), lines[i].size());
          lines[i] = std::string(rng() % 9, ' ') + lines[i].substr(p);
          break;
        }
        case 3:
          std::swap(lines[i], lines[2 + rng() % (lines.size() - 2)]);
          break;
        case 4: {
          const std::size_t colon = lines[i].find(": ");
          if (colon != std::string::npos) {
            lines[i] = lines[i].substr(0, colon + 2) + scalars[rng() % scalars.size()];
          }
          break;
        }
        case 5:
          lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(i),
                       std::string(rng() % 7, ' ') + keys[rng() % keys.size()] +
                           (rng() % 2 ? ": " + scalars[rng() % scalars.size()] : ":"));
          break;
        default:
          lines.resize(i);
          break;
      }
    }
    std::string text;
    for (const std::string& line : lines) text += line + "\n";
    try {
      const StereoCalibration c = ParseStereoCalibration(text, "mutated");
      EXPECT_FALSE(c.Check()) << text;
      ++accepted;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "escaped: " << e.what() << "\n--- input ---\n" << text;
    }
  }
  std::cout << "[ measured ] line-mutated files: " << accepted << " of 3000 accepted\n";
}

}  // namespace
}  // namespace toolframe::camera
