// Export and import of tool frames in every controller format (docs/export-formats.md).
//
// Three kinds of check: (1) round trips export -> import over thousands of random rotations and the
// singular ones, compared as matrices; (2) each convention checked against a rotation built here
// from Eigen::AngleAxisd (not from core/rotation.h), by reading the numbers out of the exported
// text; (3) the vendors' own documented examples (tests/formats/data/vendor) read back to the
// transform their documentation states.
#include "toolframe/formats/formats.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <regex>
#include <sstream>

#include "common/test_util.h"
#include "toolframe/core/error.h"
#include "toolframe/tool/tool_file.h"

namespace toolframe::formats {
namespace {

using ::testing::HasSubstr;
// The whole message of the InputError `fn` throws ("" and a test failure when none).
template <typename Fn>
std::string CatchInputError(Fn&& fn) {
  return toolframe::testing::CatchInputError(std::forward<Fn>(fn)).what();
}

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// The issue's round-trip requirement: 1e-6 m in translation, 1e-6 in every rotation-matrix entry.
constexpr double kRoundTripToleranceM = 1e-6;
constexpr double kRoundTripToleranceEntry = 1e-6;

std::filesystem::path VendorDir() {
  return toolframe::testing::SourceDir() / "tests" / "formats" / "data" / "vendor";
}

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

tool::ToolFrame MakeTool(const Rigid3& hand_from_tip, const std::string& name = "drill") {
  tool::ToolFrame tool = tool::MakeToolFrame(name, "hand", "tool_tip", hand_from_tip, "stereo-tip");
  tool.provenance.created_utc = "2026-12-12T15:30:00Z";
  tool.quality.usable = true;
  tool.quality.reason.clear();
  tool.quality.views_used = 12;
  tool.quality.residual_rms_m = 0.0008;
  return tool;
}

const Format& Get(std::string_view name) {
  const Format* format = FindFormat(name);
  if (format == nullptr) throw std::runtime_error("no format " + std::string(name));
  return *format;
}

ImportedTool Import(const Format& format, const std::string& text,
                    const ImportOptions& options = {}) {
  return formats::Import(format, text, "snippet", options);
}

ImportedTool ImportVendor(std::string_view format, const std::string& file,
                          const ImportOptions& options = {}) {
  return formats::Import(Get(format), ReadText(VendorDir() / file), file, options);
}

struct Errors {
  double translation_m = 0.0;
  double rotation_entry = 0.0;
};

Errors Compare(const Rigid3& expected, const Rigid3& actual) {
  return {(expected.translation - actual.translation).cwiseAbs().maxCoeff(),
          (expected.RotationMatrix() - actual.RotationMatrix()).cwiseAbs().maxCoeff()};
}

// Uniform random rotation (normalised 4-D Gaussian) and a translation within a 1 m cube.
Rigid3 RandomTransform(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> position(-0.5, 0.5);
  Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
  q.normalize();
  return Rigid3(q, Eigen::Vector3d(position(rng), position(rng), position(rng)));
}

Eigen::Matrix3d Aa(double angle_rad, const Eigen::Vector3d& axis) {
  return Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
}

// The rotations where conventions break: 180 degrees about each axis and diagonals, pitch +-90
// degrees for every Euler order used here (and a hair away from it), tiny rotations.
std::vector<Eigen::Matrix3d> SingularRotations() {
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX(), y = Eigen::Vector3d::UnitY(),
                        z = Eigen::Vector3d::UnitZ();
  std::vector<Eigen::Matrix3d> out = {Eigen::Matrix3d::Identity()};
  for (const Eigen::Vector3d& axis :
       {x, y, z, Eigen::Vector3d(x + y), Eigen::Vector3d(y + z), Eigen::Vector3d(x - z),
        Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(-1, 2, 0.5)}) {
    out.push_back(Aa(kPi, axis));
    out.push_back(Aa(kPi - 1e-9, axis));
    out.push_back(Aa(1e-9, axis));
    out.push_back(Aa(1e-5, axis));
  }
  for (double pitch : {kPi / 2, -kPi / 2, kPi / 2 - 1e-7, -kPi / 2 + 1e-7, kPi / 2 - 1e-3}) {
    for (double outer : {0.0, 0.3, -2.5, kPi}) {
      // ZYX (KUKA, FANUC, Yaskawa, URDF): middle rotation about y.
      out.push_back(Aa(outer, z) * Aa(pitch, y) * Aa(0.7, x));
      // XYZ intrinsic (Staubli): middle rotation about y as well, outer ones swapped.
      out.push_back(Aa(outer, x) * Aa(pitch, y) * Aa(-1.1, z));
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Round trips.

TEST(FormatsRoundTrip, EveryFormatRandomAndSingularRotations) {
  std::mt19937_64 rng(20261212);  // fixed seed: the same rotations on every run
  std::vector<Rigid3> transforms;
  transforms.reserve(3100);
  for (int i = 0; i < 3000; ++i) transforms.push_back(RandomTransform(rng));
  std::uniform_real_distribution<double> position(-0.5, 0.5);
  for (const Eigen::Matrix3d& r : SingularRotations()) {
    transforms.emplace_back(r, Eigen::Vector3d(position(rng), position(rng), position(rng)));
  }
  transforms.emplace_back(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  transforms.emplace_back(Aa(kPi, Eigen::Vector3d::UnitX()), Eigen::Vector3d(-0.9, 0.9, -0.9));

  for (const Format& format : Formats()) {
    Errors worst;
    for (const Rigid3& t : transforms) {
      ExportOptions options;
      options.mass_kg = 2.0;  // exercise the load lines as well
      const ExportResult exported = Export(format, MakeTool(t), options);
      const ImportedTool imported = Import(format, exported.text);
      const Errors e = Compare(t, imported.parent_from_child);
      worst.translation_m = std::max(worst.translation_m, e.translation_m);
      worst.rotation_entry = std::max(worst.rotation_entry, e.rotation_entry);
      ASSERT_LE(e.translation_m, kRoundTripToleranceM) << format.name << "\n" << exported.text;
      ASSERT_LE(e.rotation_entry, kRoundTripToleranceEntry) << format.name << "\n" << exported.text;
    }
    // Reported in docs/results.md.
    std::cout << "[ worst    ] " << format.name << " (" << format.precision << "): translation "
              << worst.translation_m << " m, rotation entry " << worst.rotation_entry << " over "
              << transforms.size() << " transforms\n";
  }
}

TEST(FormatsRoundTrip, FramesNamesAndLoadSurvive) {
  const Rigid3 t(Aa(0.4, Eigen::Vector3d(1, 2, 3)), Eigen::Vector3d(0.01, -0.02, 0.3));
  ExportOptions options;
  options.mass_kg = 1.25;
  options.cog_in_parent_m = Eigen::Vector3d(0.0, 0.001, 0.05);
  options.index = 3;
  const tool::ToolFrame tool = MakeTool(t, "drill_3mm");
  for (std::string_view name : {"urdf", "ros2", "ros2-launch", "json", "yaml"}) {
    const ImportedTool imported = Import(Get(name), Export(Get(name), tool, options).text);
    EXPECT_EQ(imported.parent_frame, "hand") << name;
    EXPECT_EQ(imported.child_frame, "tool_tip") << name;
  }
  for (std::string_view name : {"kuka", "fanuc", "yaskawa"}) {
    const ImportedTool imported = Import(Get(name), Export(Get(name), tool, options).text);
    ASSERT_TRUE(imported.index.has_value()) << name;
    EXPECT_EQ(*imported.index, 3) << name;
  }
  for (std::string_view name : {"kuka", "abb", "ur", "yaskawa"}) {
    const ImportedTool imported = Import(Get(name), Export(Get(name), tool, options).text);
    ASSERT_TRUE(imported.mass_kg.has_value()) << name;
    // Tolerance: masses are written with 3-4 decimals, the centre of gravity with 4 (mm) or 8 (m).
    EXPECT_NEAR(*imported.mass_kg, 1.25, 1e-3) << name;
    ASSERT_TRUE(imported.cog_in_parent_m.has_value()) << name;
    EXPECT_LE((*imported.cog_in_parent_m - *options.cog_in_parent_m).cwiseAbs().maxCoeff(), 1e-6)
        << name;
  }
  for (std::string_view name : {"kuka", "abb", "yaskawa", "staubli", "json", "yaml"}) {
    EXPECT_EQ(Import(Get(name), Export(Get(name), tool, options).text).name, "drill_3mm") << name;
  }
}

// ---------------------------------------------------------------------------------------------
// Conventions, checked against rotations built here from elementary rotations.

// The numbers after `label` in `text`, e.g. Numbers(text, R"(A\s*)") for KUKA.
double NumberAfter(const std::string& text, const std::string& pattern) {
  std::smatch match;
  const std::regex re(pattern + R"(\(?\s*([-+]?[0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?))");
  if (!std::regex_search(text, match, re)) {
    ADD_FAILURE() << "no match for " << pattern << " in\n" << text;
    return NAN;
  }
  return std::stod(match[1].str());
}

std::vector<double> NumbersIn(const std::string& text) {
  std::vector<double> out;
  const std::regex re(R"([-+]?[0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
       ++it) {
    out.push_back(std::stod(it->str()));
  }
  return out;
}

// The last line of `text` holding `needle`.
std::string LineWith(const std::string& text, const std::string& needle) {
  std::string found;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.find(needle) != std::string::npos && line.find_first_of(";!#/") != 0) found = line;
  }
  return found;
}

// Exported angles are written with 5 decimals (deg) or 8-9 (rad); compared within half a unit of
// the last written decimal plus rounding of the conversion.
constexpr double kDegTolerance = 1e-5;
constexpr double kRadTolerance = 1e-8;
constexpr double kMmTolerance = 1e-4;

const Eigen::Vector3d kX = Eigen::Vector3d::UnitX();
const Eigen::Vector3d kY = Eigen::Vector3d::UnitY();
const Eigen::Vector3d kZ = Eigen::Vector3d::UnitZ();

TEST(FormatsConvention, KukaAbcIsRzRyRx) {
  const Rigid3 t(Aa(30 * kDeg, kZ) * Aa(-20 * kDeg, kY) * Aa(45 * kDeg, kX),
                 Eigen::Vector3d(0.1, -0.2, 0.3));
  const std::string line = LineWith(Export(Get("kuka"), MakeTool(t), {}).text, "TOOL_DATA[1]");
  EXPECT_NEAR(NumberAfter(line, R"(X )"), 100.0, kMmTolerance);
  EXPECT_NEAR(NumberAfter(line, R"(Y )"), -200.0, kMmTolerance);
  EXPECT_NEAR(NumberAfter(line, R"(Z )"), 300.0, kMmTolerance);
  EXPECT_NEAR(NumberAfter(line, R"(A )"), 30.0, kDegTolerance);
  EXPECT_NEAR(NumberAfter(line, R"(B )"), -20.0, kDegTolerance);
  EXPECT_NEAR(NumberAfter(line, R"(C )"), 45.0, kDegTolerance);
}

TEST(FormatsConvention, FanucWprIsRzRyRx) {
  const Rigid3 t(Aa(30 * kDeg, kZ) * Aa(-20 * kDeg, kY) * Aa(45 * kDeg, kX),
                 Eigen::Vector3d(0.1, -0.2, 0.3));
  ExportOptions options;
  options.index = 2;
  options.position_register = 7;
  const std::string text = Export(Get("fanuc"), MakeTool(t), options).text;
  EXPECT_NEAR(NumberAfter(text, R"(PR\[7,1\]=)"), 100.0, kMmTolerance);
  EXPECT_NEAR(NumberAfter(text, R"(PR\[7,2\]=)"), -200.0, kMmTolerance);
  EXPECT_NEAR(NumberAfter(text, R"(PR\[7,4\]=)"), 45.0, kDegTolerance);   // W about x
  EXPECT_NEAR(NumberAfter(text, R"(PR\[7,5\]=)"), -20.0, kDegTolerance);  // P about y
  EXPECT_NEAR(NumberAfter(text, R"(PR\[7,6\]=)"), 30.0, kDegTolerance);   // R about z
  EXPECT_THAT(text, HasSubstr("PR[7,2]=(-200.0000)"));  // negative constants in parentheses
  EXPECT_THAT(text, HasSubstr("UTOOL[2]=PR[7]"));
}

TEST(FormatsConvention, YaskawaRxRyRzIsRzRyRx) {
  const Rigid3 t(Aa(30 * kDeg, kZ) * Aa(-20 * kDeg, kY) * Aa(45 * kDeg, kX),
                 Eigen::Vector3d(0.1, -0.2, 0.3));
  const std::string text = Export(Get("yaskawa"), MakeTool(t), {}).text;
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);  // //TOOL 1
  std::getline(in, line);  // ///NAME
  std::getline(in, line);
  const std::vector<double> v = NumbersIn(line);
  ASSERT_EQ(v.size(), 6u);
  EXPECT_NEAR(v[0], 100.0, kMmTolerance);
  EXPECT_NEAR(v[3], 45.0, kDegTolerance);
  EXPECT_NEAR(v[4], -20.0, kDegTolerance);
  EXPECT_NEAR(v[5], 30.0, kDegTolerance);
}

TEST(FormatsConvention, StaubliIsRxRyRz) {
  const Rigid3 t(Aa(10 * kDeg, kX) * Aa(20 * kDeg, kY) * Aa(30 * kDeg, kZ),
                 Eigen::Vector3d(0.1, -0.2, 0.3));
  const std::string text = Export(Get("staubli"), MakeTool(t), {}).text;
  EXPECT_NEAR(NumberAfter(text, R"( x=")"), 100.0, kMmTolerance);
  EXPECT_NEAR(NumberAfter(text, R"( rx=")"), 10.0, kDegTolerance);
  EXPECT_NEAR(NumberAfter(text, R"( ry=")"), 20.0, kDegTolerance);
  EXPECT_NEAR(NumberAfter(text, R"( rz=")"), 30.0, kDegTolerance);
  EXPECT_THAT(text, HasSubstr("fatherId=\"flange[0]\""));
}

TEST(FormatsConvention, UrdfRpyIsFixedAxes) {
  const Rigid3 t(Aa(0.3, kZ) * Aa(0.2, kY) * Aa(0.1, kX), Eigen::Vector3d(0.1, -0.2, 0.3));
  const std::string text = Export(Get("urdf"), MakeTool(t), {}).text;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(text, m, std::regex(R"(rpy="([^"]*)\")")));
  const std::vector<double> rpy = NumbersIn(m[1].str());
  ASSERT_EQ(rpy.size(), 3u);
  EXPECT_NEAR(rpy[0], 0.1, kRadTolerance);
  EXPECT_NEAR(rpy[1], 0.2, kRadTolerance);
  EXPECT_NEAR(rpy[2], 0.3, kRadTolerance);
  ASSERT_TRUE(std::regex_search(text, m, std::regex(R"(xyz="([^"]*)\")")));
  EXPECT_EQ(NumbersIn(m[1].str()), (std::vector<double>{0.1, -0.2, 0.3}));
  EXPECT_THAT(text, HasSubstr("<parent link=\"hand\"/>"));
  EXPECT_THAT(text, HasSubstr("<child link=\"tool_tip\"/>"));
}

TEST(FormatsConvention, AbbQuaternionIsScalarFirst) {
  const Rigid3 t(Aa(45 * kDeg, kY), Eigen::Vector3d(0.0974, 0, 0.2231));
  const std::string text = Export(Get("abb"), MakeTool(t), {}).text;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(text, m, std::regex(R"(\[TRUE,\[\[([^\]]*)\],\[([^\]]*)\]\])")));
  const std::vector<double> xyz = NumbersIn(m[1].str());
  const std::vector<double> q = NumbersIn(m[2].str());
  ASSERT_EQ(q.size(), 4u);
  EXPECT_NEAR(xyz[0], 97.4, kMmTolerance);
  EXPECT_NEAR(xyz[2], 223.1, kMmTolerance);
  // q1 = cos(22.5 deg) (the scalar), q3 = sin(22.5 deg): 8 decimals written.
  EXPECT_NEAR(q[0], std::cos(22.5 * kDeg), 1e-8);
  EXPECT_NEAR(q[1], 0.0, 1e-8);
  EXPECT_NEAR(q[2], std::sin(22.5 * kDeg), 1e-8);
  EXPECT_NEAR(q[3], 0.0, 1e-8);
}

TEST(FormatsConvention, UrRotationVectorIsAxisTimesAngle) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, -2, 2).normalized();
  const Rigid3 t(Aa(2.0, axis), Eigen::Vector3d(0.1, -0.2, 0.3));
  const std::string text = Export(Get("ur"), MakeTool(t), {}).text;
  const std::vector<double> v = NumbersIn(LineWith(text, "set_tcp"));
  ASSERT_EQ(v.size(), 6u);
  EXPECT_NEAR(v[0], 0.1, kRadTolerance);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(v[3 + i], 2.0 * axis[i], kRadTolerance);
}

TEST(FormatsConvention, UrNear180DegreesKeepsTheAngleAtMostPi) {
  // At 180 degrees +- rounding the rotation vector must still be axis * angle with angle <= pi, so
  // that UR's controller and the reader agree; the sign of the axis is free at exactly pi.
  for (const Eigen::Vector3d& axis : {kX, kY, kZ, Eigen::Vector3d(Eigen::Vector3d(1, 1, 0))}) {
    for (double angle : {kPi, kPi - 1e-7, kPi - 1e-3}) {
      const Rigid3 t(Aa(angle, axis), Eigen::Vector3d::Zero());
      const std::vector<double> v =
          NumbersIn(LineWith(Export(Get("ur"), MakeTool(t), {}).text, "set_tcp"));
      ASSERT_EQ(v.size(), 6u);
      const Eigen::Vector3d r(v[3], v[4], v[5]);
      EXPECT_LE(r.norm(), kPi + 1e-8);
      EXPECT_NEAR(r.norm(), angle, 1e-7);  // 8 decimals per component
      EXPECT_NEAR(std::abs(r.normalized().dot(axis.normalized())), 1.0, 1e-7);
    }
  }
}

TEST(FormatsConvention, Ros2QuaternionIsXyzwAndFramesAreParentChild) {
  const Eigen::Quaterniond q(Aa(1.0, Eigen::Vector3d(0, 1, 1)));
  const Rigid3 t(q, Eigen::Vector3d(0.1, -0.2, 0.3));
  const std::string text = Export(Get("ros2"), MakeTool(t), {}).text;
  EXPECT_NEAR(NumberAfter(text, R"(--qx )"), q.x(), 1e-9);
  EXPECT_NEAR(NumberAfter(text, R"(--qy )"), q.y(), 1e-9);
  EXPECT_NEAR(NumberAfter(text, R"(--qz )"), q.z(), 1e-9);
  EXPECT_NEAR(NumberAfter(text, R"(--qw )"), q.w(), 1e-9);
  EXPECT_THAT(text, HasSubstr("--frame-id hand --child-frame-id tool_tip"));
}

// ---------------------------------------------------------------------------------------------
// Vendors' documented examples.

void ExpectTransform(const ImportedTool& tool, const Eigen::Matrix3d& rotation,
                     const Eigen::Vector3d& translation_m, double rotation_tolerance) {
  EXPECT_LE((tool.parent_from_child.translation - translation_m).cwiseAbs().maxCoeff(), 1e-12)
      << tool.parent_from_child.translation.transpose();
  EXPECT_LE((tool.parent_from_child.RotationMatrix() - rotation).cwiseAbs().maxCoeff(),
            rotation_tolerance)
      << tool.parent_from_child.RotationMatrix();
}

TEST(FormatsVendorExamples, UrManualSetTcp) {
  // "x=0mm, y=200mm, z=300mm, rotation vector is rx=0 deg, ry=180 deg": 3.14 rad about y.
  for (const char* file : {"ur-manual.script", "ur-manual-named.script"}) {
    const ImportedTool tool = ImportVendor("ur", file);
    ExpectTransform(tool, Aa(3.14, kY), Eigen::Vector3d(0, 0.2, 0.3), 1e-15);
  }
  EXPECT_EQ(ImportVendor("ur", "ur-manual-named.script").name, "custom_tcp_name");
}

TEST(FormatsVendorExamples, UrPolyScopeHeaderWithSetTargetPayload) {
  // The header PolyScope writes into a program (SW 5.x); mass 1.2 kg added to make it non-zero.
  const ImportedTool tool =
      Import(Get("ur"),
             "set_tcp(p[0.0,0.0,0.1,0.0,0.0,0.0])\n"
             "set_target_payload(1.200000, [0.000000, 0.000000, 0.050000], "
             "[0.000000, 0.000000, 0.000000, 0.000000, 0.000000, 0.000000])\n");
  ExpectTransform(tool, Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.1), 0.0);
  ASSERT_TRUE(tool.mass_kg.has_value());
  EXPECT_EQ(*tool.mass_kg, 1.2);
  EXPECT_EQ(*tool.cog_in_parent_m, Eigen::Vector3d(0, 0, 0.05));
}

TEST(FormatsVendorExamples, AbbManualGripper) {
  // "The X and Z directions of the tool are rotated 45 deg in relation to the wrist coordinate
  // system", TCP 97.4 mm along x and 223.1 mm along z, 5 kg, cog (23, 0, 75) mm. The manual's
  // quaternion [0.924, 0, 0.383, 0] has 3 decimals: 45 deg about y to within 4e-4 per entry.
  const ImportedTool tool = ImportVendor("abb", "abb-manual.mod");
  EXPECT_EQ(tool.name, "gripper");
  ExpectTransform(tool, Aa(45 * kDeg, kY), Eigen::Vector3d(0.0974, 0, 0.2231), 4e-4);
  ASSERT_TRUE(tool.mass_kg.has_value());
  EXPECT_EQ(*tool.mass_kg, 5.0);
  EXPECT_LE((*tool.cog_in_parent_m - Eigen::Vector3d(0.023, 0, 0.075)).norm(), 1e-15);
  ASSERT_EQ(tool.warnings.size(), 1u);  // norm 1.00023, renormalised
  EXPECT_THAT(tool.warnings[0], HasSubstr("renormalised"));
}

TEST(FormatsVendorExamples, AbbControllerModuleWithSeveralTooldata) {
  const std::string message = CatchInputError([] { ImportVendor("abb", "abb-controller.mod"); });
  EXPECT_THAT(message, HasSubstr("2 tooldata (Gripper, Gripper_Sleeve_Horizontal)"));
  ImportOptions options;
  options.name = "Gripper_Sleeve_Horizontal";
  const ImportedTool tool = ImportVendor("abb", "abb-controller.mod", options);
  const Eigen::Quaterniond q = Eigen::Quaterniond(0.99998, 0.00625, 0, 0).normalized();
  ExpectTransform(tool, q.toRotationMatrix(), Eigen::Vector3d(0, -0.021, 1.7), 1e-15);
  EXPECT_EQ(*tool.mass_kg, 25.0);
}

TEST(FormatsVendorExamples, KukaConfigDat) {
  EXPECT_THAT(CatchInputError([] { ImportVendor("kuka", "kuka-config.dat"); }),
              HasSubstr("4 TOOL_DATA entries (1, 2, 3, 4): choose one with --index"));
  ImportOptions options;
  options.index = 1;
  ImportedTool tool = ImportVendor("kuka", "kuka-config.dat", options);
  EXPECT_EQ(tool.name, "TOOL 1");
  ExpectTransform(tool, Aa(-90 * kDeg, kZ) * Aa(-90 * kDeg, kY) * Aa(-90 * kDeg, kX),
                  Eigen::Vector3d(0, 0, 0.38079), 1e-15);
  EXPECT_EQ(*tool.mass_kg, 210.0);
  options.index = 3;
  tool = ImportVendor("kuka", "kuka-config.dat", options);
  ExpectTransform(tool, Aa(kPi, kZ), Eigen::Vector3d(-0.18674, 0.093, 0.42074), 1e-15);
  options.index = 4;
  tool = ImportVendor("kuka", "kuka-config.dat", options);
  EXPECT_EQ(tool.name, "");    // " " is KRL's empty name
  EXPECT_FALSE(tool.mass_kg);  // M -1: not defined
  options.index = 5;
  EXPECT_THAT(CatchInputError([&] { ImportVendor("kuka", "kuka-config.dat", options); }),
              HasSubstr("no TOOL_DATA[5]"));
}

TEST(FormatsVendorExamples, KukaExponentNotation) {
  const ImportedTool tool = ImportVendor("kuka", "kuka-krc2.dat");
  ExpectTransform(tool, Aa(45 * kDeg, kY), Eigen::Vector3d(0.107147003, 6.19999992e-08, 0.313237),
                  1e-15);
}

TEST(FormatsVendorExamples, FanucHandWrittenTooldata) {
  // PR[1,1..6] = 1231, 43142, 154 (mm), 5498, 453, 4965 (deg) then UTOOL[1]=PR[1].
  const ImportedTool tool = ImportVendor("fanuc", "fanuc-tooldata.ls");
  EXPECT_EQ(*tool.index, 1);
  EXPECT_EQ(tool.name, "tooldata");
  ExpectTransform(tool, Aa(4965 * kDeg, kZ) * Aa(453 * kDeg, kY) * Aa(5498 * kDeg, kX),
                  Eigen::Vector3d(1.231, 43.142, 0.154), 1e-12);
}

TEST(FormatsVendorExamples, FanucControllerStyle) {
  // PR comments, the zeroing idiom, a negative constant in parentheses, a non-constant assignment
  // overwritten by a constant.
  const ImportedTool tool = ImportVendor("fanuc", "fanuc-controller.ls");
  EXPECT_EQ(*tool.index, 2);
  ExpectTransform(tool, Aa(90 * kDeg, kZ), Eigen::Vector3d(0.0125, 0, -0.1), 1e-15);
}

TEST(FormatsVendorExamples, YaskawaToolCnd) {
  const ImportedTool tool = ImportVendor("yaskawa", "yaskawa-tool.cnd");
  EXPECT_EQ(tool.name, "STANDARD TOOL");
  ExpectTransform(tool, Aa(90 * kDeg, kY), Eigen::Vector3d::Zero(), 1e-15);
  EXPECT_EQ(*tool.mass_kg, 104.011);
  EXPECT_LE((*tool.cog_in_parent_m - Eigen::Vector3d(-0.016507, -0.021039, -0.136477)).norm(),
            1e-15);
}

TEST(FormatsVendorExamples, YaskawaToolCndWithCrcAndCrlf) {
  EXPECT_THAT(CatchInputError([] { ImportVendor("yaskawa", "yaskawa-crc.cnd"); }),
              HasSubstr("choose one with --index"));
  ImportOptions options;
  options.index = 0;
  const ImportedTool tool = ImportVendor("yaskawa", "yaskawa-crc.cnd", options);
  EXPECT_EQ(tool.name, "R1 STANDARD TOOL");
  ExpectTransform(tool, Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.135056, 0.022096, 0.264636),
                  0.0);
  EXPECT_FALSE(tool.mass_kg);
  options.index = 1;
  EXPECT_EQ(ImportVendor("yaskawa", "yaskawa-crc.cnd", options).name, "");
}

TEST(FormatsVendorExamples, StaubliRoboDkTool) {
  const ImportedTool tool = ImportVendor("staubli", "staubli-robodk.dtx");
  EXPECT_EQ(tool.name, "tCurrentTool");
  ExpectTransform(tool, Aa(-90.190 * kDeg, kX) * Aa(-0.880 * kDeg, kY) * Aa(89.997 * kDeg, kZ),
                  Eigen::Vector3d(-0.005972, 0.209431, 0.055323), 1e-15);
}

TEST(FormatsVendorExamples, UrdfTutorialFixedJoint) {
  const ImportedTool tool = ImportVendor("urdf", "urdf-tutorial.urdf");
  EXPECT_EQ(tool.name, "base_to_right_leg");
  EXPECT_EQ(tool.parent_frame, "base_link");
  EXPECT_EQ(tool.child_frame, "right_leg");
  ExpectTransform(tool, Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, -0.22, 0.25), 0.0);
  ImportOptions options;
  options.name = "gripper_extension";
  EXPECT_THAT(CatchInputError([&] { ImportVendor("urdf", "urdf-tutorial.urdf", options); }),
              HasSubstr("of type prismatic, not fixed"));
}

TEST(FormatsVendorExamples, Ros2TutorialCommandsAndLaunchFile) {
  for (const auto& [format, file] : std::vector<std::pair<std::string, std::string>>{
           {"ros2", "ros2-tutorial.sh"},
           {"ros2", "ros2-tutorial-quaternion.sh"},
           {"ros2-launch", "ros2-tutorial.launch.yaml"}}) {
    const ImportedTool tool = ImportVendor(format, file);
    EXPECT_EQ(tool.parent_frame, "world") << file;
    EXPECT_EQ(tool.child_frame, "mystaticturtle") << file;
    ExpectTransform(tool, Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 1), 0.0);
  }
}

TEST(FormatsVendorExamples, Ros2DeprecatedPositionalForms) {
  // 8 arguments: x y z YAW pitch roll (yaw first); 9: x y z qx qy qz qw. Both: 90 deg about z.
  EXPECT_THAT(CatchInputError([] { ImportVendor("ros2", "ros2-positional.sh"); }),
              HasSubstr("choose one with --name"));
  for (const char* child : {"tcp_ypr", "tcp_quat"}) {
    ImportOptions options;
    options.name = child;
    const ImportedTool tool = ImportVendor("ros2", "ros2-positional.sh", options);
    EXPECT_EQ(tool.parent_frame, "flange");
    ExpectTransform(tool, Aa(kPi / 2, kZ), Eigen::Vector3d(0.1, 0.2, 0.3), 1e-15);
  }
}

// ---------------------------------------------------------------------------------------------
// Options and refusals of the writers.

TEST(FormatsExport, MountComposesFlangeFromHand) {
  const Rigid3 hand_from_tip(Aa(0.5, kX), Eigen::Vector3d(0, 0, 0.2));
  const Rigid3 flange_from_hand(Aa(kPi / 2, kZ), Eigen::Vector3d(0, 0, 0.05));
  ExportOptions options;
  options.mount = tool::MakeToolFrame("adapter", "flange", "hand", flange_from_hand, "manual");
  const ImportedTool imported =
      Import(Get("json"), Export(Get("json"), MakeTool(hand_from_tip), options).text);
  EXPECT_EQ(imported.parent_frame, "flange");
  const Errors e = Compare(flange_from_hand * hand_from_tip, imported.parent_from_child);
  EXPECT_LE(e.translation_m, 1e-15);  // shortest round-trip decimals: exact to rounding
  EXPECT_LE(e.rotation_entry, 1e-15);

  options.mount->child_frame = "palm";
  try {
    Export(Get("kuka"), MakeTool(hand_from_tip), options);
    ADD_FAILURE() << "a mount whose frames do not cancel must be refused";
  } catch (const ExportError& error) {
    EXPECT_THAT(error.what(), HasSubstr("\"palm\" is not the tool's parent frame \"hand\""));
  }
}

TEST(FormatsExport, NamesAreCheckedOrMadeValidWithAWarning) {
  const tool::ToolFrame tool = MakeTool(Rigid3::Identity(), "3 mm drill-bit");
  ExportResult abb = Export(Get("abb"), tool, {});
  EXPECT_THAT(abb.text, HasSubstr("PERS tooldata t3_mm_drill_bit:="));
  EXPECT_THAT(abb.warnings, ::testing::Contains(HasSubstr("written as \"t3_mm_drill_bit\"")));
  EXPECT_THAT(abb.warnings, ::testing::Contains(HasSubstr("placeholder 1.0 kg")));
  ExportOptions options;
  options.name = "bad name";
  for (std::string_view format : {"abb", "staubli", "fanuc", "kuka"}) {
    if (format == "kuka") options.name = std::string(25, 'x');
    EXPECT_THROW(Export(Get(format), tool, options), ExportError) << format;
  }
  options = {};
  options.index = 17;
  EXPECT_THROW(Export(Get("kuka"), tool, options), ExportError);
  options.index = 11;
  EXPECT_THROW(Export(Get("fanuc"), tool, options), ExportError);
  options.index = 64;
  EXPECT_THROW(Export(Get("yaskawa"), tool, options), ExportError);
  options = {};
  options.mass_kg = 0.0;
  EXPECT_THROW(Export(Get("abb"), tool, options), ExportError);
  tool::ToolFrame spaced = MakeTool(Rigid3::Identity());
  spaced.child_frame = "tool tip";
  EXPECT_THROW(Export(Get("ros2"), spaced, {}), ExportError);
}

TEST(FormatsExport, ArticulatedToolWarnsThatJointsAreNotExported) {
  tool::ToolFrame tool = MakeTool(Rigid3::Identity(), "wiper");
  tool::Joint joint;
  joint.type = "revolute";
  joint.child_frame = "flap";
  tool.joints.push_back(joint);
  EXPECT_THAT(Export(Get("kuka"), tool, {}).warnings,
              ::testing::Contains(HasSubstr("only the rigid frame")));
}

TEST(FormatsExport, UrdfWritesTheRevoluteJointSoTheChainGivesTheMovedFrame) {
  // The tool: the contact frame at angle 0, a hinge along y through (0.08, 0, 0.045).
  tool::ToolFrame tool = MakeTool(Rigid3(Aa(0.3, kX), Eigen::Vector3d(0.135, 0.0, 0.043)), "wiper");
  tool::Joint joint;
  joint.type = "revolute";
  joint.child_frame = "flap";
  joint.axis_in_parent = Eigen::Vector3d(0, 1, 0);
  joint.point_in_parent_m = Eigen::Vector3d(0.08, 0.0, 0.045);
  joint.angle_rad = 0.7;
  joint.range = std::make_pair(0.0, 1.9);
  tool.joints.push_back(joint);
  const ExportResult r = Export(Get("urdf"), tool, {});
  EXPECT_THAT(r.warnings, ::testing::Not(::testing::Contains(HasSubstr("joint"))));
  EXPECT_THAT(r.text, HasSubstr("type=\"revolute\""));
  EXPECT_THAT(r.text, HasSubstr("<axis xyz=\"0.000000000 1.000000000 0.000000000\"/>"));
  EXPECT_THAT(r.text, HasSubstr("lower=\"0.000000000\" upper=\"1.900000000\""));
  // The chain's fixed part: origin = T(-point) * parent_from_child (9 decimals written).
  const Rigid3 axis_from_child =
      Rigid3(Eigen::Quaterniond::Identity(), -joint.point_in_parent_m) * tool.parent_from_child;
  EXPECT_NEAR(axis_from_child.translation.x(), 0.055, 1e-12);
  EXPECT_THAT(r.text, HasSubstr("xyz=\"0.055000000 0.000000000 -0.002000000\""));
  // At q: T(p) R(q) T(-p) parent_from_child is the tool file's moved frame.
  const Rigid3 at_q =
      Rigid3(Eigen::Quaterniond::Identity(), joint.point_in_parent_m) *
      Rigid3(Aa(joint.angle_rad, Eigen::Vector3d::UnitY()), Eigen::Vector3d::Zero()) *
      axis_from_child;
  const Rigid3 expected = tool::ParentFromJointChild(tool, joint);
  EXPECT_NEAR((at_q.translation - expected.translation).norm(), 0.0, 1e-12);
  EXPECT_NEAR(at_q.rotation.angularDistance(expected.rotation), 0.0, 1e-12);
}

TEST(FormatsExport, HeaderCommentsDoNotBreakTheFormat) {
  // Text from the tool file reaches the comments; a tool name may hold any characters (an XML
  // "--", a newline), and no writer may let them break the snippet.
  tool::ToolFrame tool = MakeTool(Rigid3(Aa(1.0, kX), Eigen::Vector3d(0.1, 0, 0)), "a--b\nc");
  tool.quality.usable = false;
  tool.quality.reason = "ambiguous -- see log";
  for (const Format& format : Formats()) {
    ExportOptions options;
    if (format.name == "fanuc") options.name = "UTOOL1";
    const ExportResult exported = Export(format, tool, options);
    const ImportedTool imported = Import(format, exported.text);
    EXPECT_LE(Compare(tool.parent_from_child, imported.parent_from_child).rotation_entry, 1e-6)
        << format.name;
  }
}

// ---------------------------------------------------------------------------------------------
// Bad input: the reader names the place and the reason.

struct BadCase {
  std::string format;
  std::string text;
  std::string expected;  // substring of the error message
};

TEST(FormatsImport, BadInputNamesThePlace) {
  const std::vector<BadCase> cases = {
      {"kuka", "", "no TOOL_DATA"},
      {"kuka", "TOOL_DATA[1]={X 1,Y 2,Z 3,A 0,B 0}", "member C is missing"},
      {"kuka", "TOOL_DATA[1]={X 1,Y 2,Z 3,A 0,B 0,C 0,D 1}", "unknown member D"},
      {"kuka", "TOOL_DATA[1]={X 1,X 2,Y 2,Z 3,A 0,B 0,C 0}", "member X given twice"},
      {"kuka", "\n TOOL_DATA[1]={X 1,Y two,Z 3,A 0,B 0,C 0}", "line 2, column 22"},
      {"kuka", "TOOL_DATA[1]={X 1,Y 2,Z 3,A 0,B 0,C 0", "expected '}'"},
      {"kuka", "TOOL_DATA[0]={X 1,Y 2,Z 3,A 0,B 0,C 0}", "positive integer"},
      {"abb", "PERS tooldata t:=[TRUE,[[1,2,3],[1,0,0]],[1,[0,0,0],[1,0,0,0],0,0,0]];",
       "list of 4 values"},
      {"abb", "PERS tooldata t:=[TRUE,[[1,2,3],[2,0,0,0]],[1,[0,0,0],[1,0,0,0],0,0,0]];",
       "quaternion norm is 2"},
      {"abb", "PERS tooldata t:=[FALSE,[[1,2,3],[1,0,0,0]],[1,[0,0,0],[1,0,0,0],0,0,0]];",
       "stationary tool"},
      {"abb", "PERS tooldata t:=[TRUE,[[1,2,3],[1,0,0,0]],[1,[0,0,0],[1,0,0,0],0,0,0]]",
       "expected ';'"},
      {"abb", "PERS tooldata t:=[TRUE,[[1,2,x],[1,0,0,0]],[1,[0,0,0],[1,0,0,0],0,0,0]];",
       "expected a number"},
      {"abb", "! nothing here", "no 'PERS tooldata"},
      {"ur", "set_tcp(p[0,0,0,0,0])", "between pose values"},
      {"ur", "set_tcp(p[0,0,0,0,0,nan])", "expected a number"},
      {"ur", "set_tcp(p[0,0,0,0,0,0])\nset_tcp(p[0,0,0,0,0,0])", "2 set_tcp calls"},
      {"ur", "textmsg(\"hi\")", "no set_tcp"},
      {"fanuc", "/PROG X\n/MN\n   1:  UTOOL[1]=PR[3] ;\n/END\n", "hold no constant"},
      {"fanuc", "/PROG X\n/MN\n 1: PR[3]=LPOS ;\n 2: PR[3,1]=1 ;\n 3: UTOOL[1]=PR[3] ;\n/END\n",
       "element(s) 2 3 4 5 6"},
      {"fanuc", "/PROG X\n/MN\n 1: PR[3,7]=1 ;\n/END\n", "not one of 1..6"},
      {"fanuc", "/PROG X\n/MN\n 1: UTOOL_NUM=1 ;\n/END\n", "no UTOOL[n]=PR[k]"},
      {"yaskawa", "//TOOL 0\n///NAME A\n1,2,3,4,5\n0,0,0\n0\n", "must hold 6 numbers, not 5"},
      {"yaskawa", "//TOOL 0\n///NAME A\n1,2,3,4,5,x\n0,0,0\n0\n", "'x' is not a number"},
      {"yaskawa", "//TOOL 0\n///NAME A\n1,2,3,4,5,6\n", "ends before its line //TOOL 0 Xg,Yg,Zg"},
      {"staubli", "<Data name=\"t\" type=\"tool\"><Value key=\"0\" x=\"1e\"/></Data>",
       "x=\"1e\" is not a number"},
      {"staubli",
       "<Data name=\"t\" type=\"tool\"><Value key=\"0\" fatherId=\"tGripper[0]\"/></Data>",
       "not flange[0]"},
      {"staubli", "<Data name=\"t\" type=\"tool\"><Value key=\"1\"/></Data>",
       "no <Value key=\"0\">"},
      {"staubli", "<Data name=\"t\" type=\"tool\">", "not well-formed XML"},
      {"urdf",
       "<joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/>"
       "<origin xyz=\"0 0\"/></joint>",
       "must hold 3 numbers"},
      {"urdf", "<joint name=\"j\" type=\"fixed\"><child link=\"b\"/></joint>", "no <parent"},
      {"urdf", "<robot/>", "no <joint type=\"fixed\">"},
      {"ros2", "ros2 run tf2_ros static_transform_publisher --x 1 --frame-id a",
       "--child-frame-id"},
      {"ros2",
       "ros2 run tf2_ros static_transform_publisher --qx 1 --roll 1 --frame-id a "
       "--child-frame-id b",
       "both a quaternion"},
      {"ros2", "ros2 run tf2_ros static_transform_publisher --qw 2 --frame-id a --child-frame-id b",
       "quaternion norm is 2"},
      {"ros2",
       "ros2 run tf2_ros static_transform_publisher --speed 2 --frame-id a "
       "--child-frame-id b",
       "unknown option --speed"},
      {"ros2", "ros2 run tf2_ros static_transform_publisher 1 2 3 a b", "8 positional"},
      {"ros2-launch", "launch: [", "not valid YAML"},
      {"ros2-launch", "launch:\n  - node:\n      exec: static_transform_publisher\n",
       "has no 'args'"},
      {"json", "{\"translation_m\": [0, 0, 0]}", "quaternion_xyzw: missing"},
      {"json", "{\"matrix_row_major\": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1]}",
       "not orthonormal"},
      {"json",
       "{\"translation_m\": [0, 0, 0], \"quaternion_xyzw\": [0, 0, 0, 1], "
       "\"matrix_row_major\": [1, 0, 0, 1, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]}",
       "disagrees"},
      {"yaml", "translation_m: [0, 0]\nquaternion_xyzw: [0, 0, 0, 1]\n", "list of 3 numbers"},
      {"ur", "set_tcp(p[1e4,0,0,0,0,0])", "beyond 1000 m: a unit error?"},
      {"yaml", "translation_m: [0, 0, a]\nquaternion_xyzw: [0, 0, 0, 1]\n", "'a' is not a number"},
  };
  for (const BadCase& c : cases) {
    const std::string message = CatchInputError([&] { Import(Get(c.format), c.text); });
    EXPECT_THAT(message, HasSubstr(c.expected)) << c.format << ": " << c.text;
    EXPECT_THAT(message, HasSubstr("snippet")) << "the error names the file";
  }
}

TEST(FormatsImport, RandomGarbageNeverCrashes) {
  // Truncations and byte flips of valid snippets: every reader either reads a transform or throws
  // InputError, never anything else.
  std::mt19937_64 rng(7);  // fixed seed
  const tool::ToolFrame tool = MakeTool(Rigid3(Aa(1.0, kY), Eigen::Vector3d(0.1, 0.2, 0.3)));
  for (const Format& format : Formats()) {
    const std::string text = Export(format, tool, {}).text;
    std::uniform_int_distribution<std::size_t> position(0, text.size() - 1);
    for (int i = 0; i < 300; ++i) {
      std::string mutated = text;
      if (i % 2 == 0) {
        mutated.resize(position(rng));
      } else {
        mutated[position(rng)] = static_cast<char>(rng() % 128);
      }
      try {
        Import(format, mutated);
      } catch (const InputError&) {
      } catch (const std::exception& e) {
        ADD_FAILURE() << format.name << ": " << e.what() << " on\n" << mutated;
      }
    }
  }
}

}  // namespace
}  // namespace toolframe::formats
