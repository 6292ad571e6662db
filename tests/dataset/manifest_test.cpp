#include "toolframe/dataset/manifest.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "toolframe/core/error.h"
#include "toolframe/core/rotation.h"

namespace toolframe::dataset {
namespace {
using nlohmann::json;

json Matrix(const Rigid3& t) {
  json j = json::array();
  const Eigen::Matrix4d m = t.ToMatrix();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) j.push_back(m(r, c));
  }
  return j;
}

// A minimal valid manifest: one mono sensor, one frame with camera_from_hand.
json Minimal() {
  return json::parse(R"({
    "format": "toolframe.dataset/1", "name": "t",
    "sensors": {"cam": {"type": "mono", "calibration": "calib/camera.yaml"}},
    "frames": [{"id": "0", "timestamp_ns": 0, "sensor": "cam", "files": {"image": "img/0.png"},
                "camera_from_hand": [1,0,0,0, 0,1,0,0, 0,0,1,0.5, 0,0,0,1]}]})");
}

InputError Catch(const json& j) {
  try {
    ParseManifest(j, "dataset.json");
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "expected an InputError";
  return InputError("", "", "");
}

TEST(ParseManifest, MinimalIsAcceptedWithDefaults) {
  const Manifest m = ParseManifest(Minimal(), "dataset.json");
  EXPECT_EQ(m.name, "t");
  EXPECT_EQ(m.base_frame, "base");
  EXPECT_EQ(m.hand_frame, "hand");
  ASSERT_EQ(m.frames.size(), 1u);
  EXPECT_EQ(m.frames[0].grasp, "");
  EXPECT_EQ(m.GraspIds(), std::vector<std::string>{""});
  // Exact: the matrix is the identity rotation with a representable translation.
  EXPECT_EQ(m.frames[0].camera_from_hand.translation, Eigen::Vector3d(0, 0, 0.5));
}

TEST(ParseManifest, ChainThroughTheBaseIsComposedWithNamesCancelling) {
  const Rigid3 base_from_camera(Eigen::Quaterniond(MatrixFromRotationVector({0.3, -1.2, 0.4})),
                                Eigen::Vector3d(0.4, 0.0, 0.9));
  const Rigid3 base_from_hand(Eigen::Quaterniond(MatrixFromRotationVector({-0.5, 0.1, 2.0})),
                              Eigen::Vector3d(0.35, 0.05, 0.3));
  json j = Minimal();
  j["sensors"]["cam"]["base_from_camera"] = Matrix(base_from_camera);
  j["frames"][0].erase("camera_from_hand");
  j["frames"][0]["base_from_hand"] = Matrix(base_from_hand);
  const Manifest m = ParseManifest(j, "dataset.json");
  // camera_from_hand = inverse(base_from_camera) * base_from_hand, written out with 4x4 matrices.
  const Eigen::Matrix4d expected =
      base_from_camera.ToMatrix().inverse() * base_from_hand.ToMatrix();
  // 1e-12: two matrix products of O(1) entries in double precision.
  EXPECT_LT((m.frames[0].camera_from_hand.ToMatrix() - expected).cwiseAbs().maxCoeff(), 1e-12);

  // A per-frame base_from_camera (a moving head) takes precedence over the sensor's static one.
  j["frames"][0]["base_from_camera"] = Matrix(Rigid3::Identity());
  const Manifest moved = ParseManifest(j, "dataset.json");
  EXPECT_LT((moved.frames[0].camera_from_hand.ToMatrix() - base_from_hand.ToMatrix())
                .cwiseAbs()
                .maxCoeff(),
            1e-12);
}

TEST(ParseManifest, DirectAndChainedPosesMustAgree) {
  json j = Minimal();
  j["sensors"]["cam"]["base_from_camera"] = Matrix(Rigid3::Identity());
  j["frames"][0]["base_from_hand"] = Matrix(Rigid3(Eigen::Quaterniond::Identity(), {0, 0, 0.5}));
  EXPECT_NO_THROW(ParseManifest(j, "dataset.json"));
  j["frames"][0]["base_from_hand"] = Matrix(Rigid3(Eigen::Quaterniond::Identity(), {0, 0, 0.6}));
  EXPECT_EQ(Catch(j).pointer(), "/frames/0/camera_from_hand");
}

TEST(ParseManifest, DemonstrationFramesNeedNoHandPose) {
  json j = Minimal();
  j["frames"][0].erase("camera_from_hand");
  EXPECT_NE(Catch(j).reason().find("chain is incomplete"), std::string::npos);
  j["frames"][0]["demonstration"] = true;
  const Manifest m = ParseManifest(j, "dataset.json");
  EXPECT_TRUE(m.frames[0].demonstration);
  EXPECT_FALSE(m.frames[0].has_hand_pose);
  // A demonstration frame that does give a pose keeps it.
  j["frames"][0]["camera_from_hand"] = Minimal()["frames"][0]["camera_from_hand"];
  EXPECT_TRUE(ParseManifest(j, "dataset.json").frames[0].has_hand_pose);
  // The flag is a boolean, not a truthy value.
  j["frames"][0]["demonstration"] = 1;
  EXPECT_EQ(Catch(j).pointer(), "/frames/0/demonstration");
  EXPECT_TRUE(ParseManifest(Minimal(), "dataset.json").frames[0].has_hand_pose);
}

TEST(ParseManifest, FrameToolOverridesTheDatasetPriorPerKey) {
  json j = Minimal();
  j["tool"] = {{"name", "drill"}, {"tip_length_m", 0.07}, {"tip_diameter_m", 0.006}};
  j["frames"][0]["tool"] = {{"tip_length_m", 0.09}};
  const Manifest m = ParseManifest(j, "dataset.json");
  EXPECT_EQ(m.frames[0].tool.name, "drill");
  EXPECT_EQ(*m.frames[0].tool.tip_length_m, 0.09);
  EXPECT_EQ(*m.frames[0].tool.tip_diameter_m, 0.006);
}

TEST(ParseManifest, UnknownExtraKeysAreIgnored) {
  json j = Minimal();
  j["future_key"] = {1, 2};
  j["frames"][0]["exposure_us"] = 800;
  j["sensors"]["cam"]["serial"] = "A1";
  EXPECT_NO_THROW(ParseManifest(j, "dataset.json"));
}

TEST(ParseManifest, TactileSensorsAndReadings) {
  json j = Minimal();
  j["sensors"]["pad"] = {{"type", "tactile"},
                         {"layout", {{"rows", 2}, {"cols", 3}, {"pitch_m", 0.005}}},
                         {"units", "N"}};
  j["frames"][0]["tactile"] = {{"pad", {0, 1, 2, 3, 4, 5}}};
  const Manifest m = ParseManifest(j, "dataset.json");
  EXPECT_EQ(m.frames[0].tactile.at("pad").size(), 6u);
  j["frames"][0]["tactile"] = {{"pad", {0, 1, 2}}};
  EXPECT_EQ(Catch(j).pointer(), "/frames/0/tactile/pad");
  j["frames"][0]["tactile"] = {{"cam", {0}}};
  EXPECT_EQ(Catch(j).pointer(), "/frames/0/tactile/cam");
}

TEST(ParseManifest, HandShapesAreReadInOrder) {
  json j = Minimal();
  j["robot"]["hand_shapes"] = json::parse(R"([
      {"type": "box", "min_m": [-0.05, -0.04, -0.01], "max_m": [0.05, 0.04, 0.01]},
      {"type": "capsule", "from_m": [0, 0, -0.2], "to_m": [0, 0, -0.01], "radius_m": 0.035}])");
  const Manifest m = ParseManifest(j, "dataset.json");
  ASSERT_EQ(m.hand_shapes.size(), 2u);
  EXPECT_EQ(m.hand_shapes[0].kind, HandShape::Kind::kBox);
  EXPECT_EQ(m.hand_shapes[0].a_m, Eigen::Vector3d(-0.05, -0.04, -0.01));
  EXPECT_EQ(m.hand_shapes[0].b_m, Eigen::Vector3d(0.05, 0.04, 0.01));
  EXPECT_EQ(m.hand_shapes[1].kind, HandShape::Kind::kCapsule);
  EXPECT_EQ(m.hand_shapes[1].b_m, Eigen::Vector3d(0, 0, -0.01));
  EXPECT_EQ(m.hand_shapes[1].radius_m, 0.035);
  EXPECT_TRUE(ParseManifest(Minimal(), "dataset.json").hand_shapes.empty());
}

struct BadCase {
  const char* name;
  std::function<void(json&)> edit;
  const char* pointer;
  const char* reason_part;
};

TEST(ParseManifest, RejectsEachViolationAtItsPointer) {
  const std::vector<BadCase> cases = {
      {"top level array", [](json& j) { j = json::array(); }, "", "top level"},
      {"missing format", [](json& j) { j.erase("format"); }, "/format", "missing"},
      {"other format", [](json& j) { j["format"] = "toolframe.dataset/2"; }, "/format",
       "unsupported"},
      {"name not a string", [](json& j) { j["name"] = 3; }, "/name", "string"},
      {"no sensors", [](json& j) { j["sensors"] = json::object(); }, "/sensors", "at least one"},
      {"unknown sensor type", [](json& j) { j["sensors"]["cam"]["type"] = "lidar"; },
       "/sensors/cam/type", "unknown sensor type"},
      {"no calibration", [](json& j) { j["sensors"]["cam"].erase("calibration"); },
       "/sensors/cam/calibration", "missing"},
      {"frames empty", [](json& j) { j["frames"] = json::array(); }, "/frames", "at least one"},
      {"frames object", [](json& j) { j["frames"] = json::object(); }, "/frames", "array"},
      {"id number", [](json& j) { j["frames"][0]["id"] = 7; }, "/frames/0/id", "string"},
      {"timestamp float", [](json& j) { j["frames"][0]["timestamp_ns"] = 0.5; },
       "/frames/0/timestamp_ns", "integer"},
      {"unknown sensor", [](json& j) { j["frames"][0]["sensor"] = "left_cam"; }, "/frames/0/sensor",
       "names no sensor"},
      {"missing image role",
       [](json& j) {
         j["frames"][0]["files"] = {{"left", "a.png"}};
       },
       "/frames/0/files/image", "missing"},
      {"absolute path", [](json& j) { j["frames"][0]["files"]["image"] = "/etc/passwd"; },
       "/frames/0/files/image", "absolute"},
      {"escaping path", [](json& j) { j["frames"][0]["files"]["image"] = "img/../../x.png"; },
       "/frames/0/files/image", "escapes"},
      {"backslash path", [](json& j) { j["frames"][0]["files"]["image"] = "img\\0.png"; },
       "/frames/0/files/image", "backslash"},
      {"escaping calibration",
       [](json& j) { j["sensors"]["cam"]["calibration"] = "../calib.yaml"; },
       "/sensors/cam/calibration", "escapes"},
      {"matrix 15 numbers", [](json& j) { j["frames"][0]["camera_from_hand"].erase(15); },
       "/frames/0/camera_from_hand", "16 numbers"},
      {"scaled rotation", [](json& j) { j["frames"][0]["camera_from_hand"][0] = 1.01; },
       "/frames/0/camera_from_hand", "orthonormal"},
      {"reflection", [](json& j) { j["frames"][0]["camera_from_hand"][10] = -1.0; },
       "/frames/0/camera_from_hand", "not a rigid transform"},
      {"bad last row", [](json& j) { j["frames"][0]["camera_from_hand"][12] = 0.1; },
       "/frames/0/camera_from_hand", "last row"},
      {"matrix entry string", [](json& j) { j["frames"][0]["camera_from_hand"][3] = "0"; },
       "/frames/0/camera_from_hand/3", "number"},
      {"no chain", [](json& j) { j["frames"][0].erase("camera_from_hand"); }, "/frames/0", "chain"},
      {"hand without camera",
       [](json& j) {
         j["frames"][0].erase("camera_from_hand");
         j["frames"][0]["base_from_hand"] = json::parse("[1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]");
       },
       "/frames/0", "base_from_camera"},
      {"duplicate id", [](json& j) { j["frames"].push_back(j["frames"][0]); }, "/frames/1/id",
       "duplicate"},
      {"decreasing time",
       [](json& j) {
         j["frames"].push_back(j["frames"][0]);
         j["frames"][1]["id"] = "1";
         j["frames"][0]["timestamp_ns"] = 10;
       },
       "/frames/1/timestamp_ns", "decrease"},
      {"negative tip length",
       [](json& j) {
         j["tool"] = {{"tip_length_m", -0.07}};
       },
       "/tool/tip_length_m", "> 0"},
      {"empty grasp", [](json& j) { j["frames"][0]["grasp"] = ""; }, "/frames/0/grasp", "empty"},
      {"target 2 numbers",
       [](json& j) {
         j["frames"][0]["target_in_camera"] = {1, 2};
       },
       "/frames/0/target_in_camera", "3 numbers"},
      {"hand shapes not an array", [](json& j) { j["robot"]["hand_shapes"] = json::object(); },
       "/robot/hand_shapes", "array"},
      {"hand shape unknown type",
       [](json& j) { j["robot"]["hand_shapes"] = json::parse(R"([{"type": "sphere"}])"); },
       "/robot/hand_shapes/0/type", "unknown hand shape"},
      {"hand box inverted",
       [](json& j) {
         j["robot"]["hand_shapes"] =
             json::parse(R"([{"type": "box", "min_m": [0, 0, 0], "max_m": [0.1, -0.1, 0.1]}])");
       },
       "/robot/hand_shapes/0/max_m", "axis 1"},
      {"hand capsule zero radius",
       [](json& j) {
         j["robot"]["hand_shapes"] = json::parse(
             R"([{"type": "capsule", "from_m": [0, 0, 0], "to_m": [0, 0, 0.1], "radius_m": 0}])");
       },
       "/robot/hand_shapes/0/radius_m", "> 0"},
  };
  for (const BadCase& c : cases) {
    json j = Minimal();
    c.edit(j);
    const InputError e = Catch(j);
    EXPECT_EQ(e.file(), "dataset.json") << c.name;
    EXPECT_EQ(e.pointer(), c.pointer) << c.name << ": " << e.what();
    EXPECT_NE(e.reason().find(c.reason_part), std::string::npos) << c.name << ": " << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << c.name;
  }
}

TEST(CheckRelativePath, AcceptsInsideAndRejectsOutside) {
  EXPECT_FALSE(CheckRelativePath("left/0000.png"));
  EXPECT_FALSE(CheckRelativePath("./a/../b.png"));
  EXPECT_FALSE(CheckRelativePath("a/b/../../c.png"));
  EXPECT_TRUE(CheckRelativePath(""));
  EXPECT_TRUE(CheckRelativePath("/abs.png"));
  EXPECT_TRUE(CheckRelativePath(".."));
  EXPECT_TRUE(CheckRelativePath("a/../../b.png"));
  EXPECT_TRUE(CheckRelativePath("."));
  EXPECT_TRUE(CheckRelativePath("a/.."));
}

}  // namespace
}  // namespace toolframe::dataset
