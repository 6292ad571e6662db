// The recorded-dataset manifest (dataset.json), format toolframe.dataset/1
// (docs/dataset-format.md).
//
// ParseManifest checks everything that can be checked from the JSON alone: required keys and types,
// rigid matrices, relative paths that stay inside the dataset, unique ids, ordered timestamps,
// known sensors, the files each sensor type needs, a complete camera-from-hand chain. The file
// system is not touched; ValidateDataset (validate.h) checks the files. Unknown extra keys are
// ignored.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "toolframe/core/rigid3.h"

namespace toolframe::dataset {

inline constexpr const char* kDatasetFormat = "toolframe.dataset/1";

enum class SensorType { kStereo, kMono, kRgbd, kTactile };
const char* SensorTypeName(SensorType type);
// Sensors whose frames are images or clouds seen from a camera (all but tactile).
bool IsCameraSensor(SensorType type);

// Pinhole intrinsics of an RGB-D sensor given inline in the manifest (no distortion).
struct RgbdIntrinsics {
  int width_px = 0;
  int height_px = 0;
  double fx_px = 0, fy_px = 0, cx_px = 0, cy_px = 0;
};

// One taxel of a tactile sensor with free layout, in the sensor frame.
struct Taxel {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit
};

struct TactileLayout {
  int rows = 0, cols = 0;  // grid layout; 0 when `taxels` is used
  double pitch_m = 0;      // grid spacing
  std::vector<Taxel> taxels;
  std::size_t ValueCount() const;  // rows * cols, or the taxel count
};

struct Sensor {
  std::string name;  // its key in "sensors"
  SensorType type = SensorType::kMono;
  std::string calibration;                 // stereo, mono: relative path of the calibration YAML
  std::optional<Rigid3> base_from_camera;  // static extrinsic (left camera for stereo)
  RgbdIntrinsics intrinsics;               // rgbd
  double depth_scale_m = 0.001;            // rgbd: depth PNG value x scale = metres
  TactileLayout layout;                    // tactile
  std::string units;                       // tactile: unit of the readings
  std::optional<Rigid3> sensor_from_hand;  // tactile
};

// What the user knows a priori about the tool; a frame's "tool" overrides the dataset's per key.
struct ToolPrior {
  std::string name;
  std::optional<double> tip_length_m;
  std::optional<double> tip_diameter_m;
};

// robot.hand_shapes (toolframe extension): the robot hand's body (palm, fingers, wrist) as simple
// shapes in the hand frame. Detectors ignore responses on its image, and a tip cannot lie in it.
struct HandShape {
  enum class Kind { kCapsule, kBox };
  Kind kind = Kind::kCapsule;
  Eigen::Vector3d a_m = Eigen::Vector3d::Zero();  // capsule: the segment's start; box: min corner
  Eigen::Vector3d b_m = Eigen::Vector3d::Zero();  // capsule: the segment's end; box: max corner
  double radius_m = 0.0;                          // capsule only
};

struct Frame {
  std::size_t index = 0;  // position in "frames"
  std::string id;
  std::int64_t timestamp_ns = 0;
  std::string sensor;
  std::string grasp;  // "" when the dataset gives none: one grasp for all
  std::map<std::string, std::string>
      files;                               // role ("left", "image", "cloud", ...) -> relative path
  std::optional<Rigid3> base_from_hand;    // as given
  std::optional<Rigid3> base_from_camera;  // as given on the frame (else the sensor's static one)
  Rigid3 camera_from_hand;                 // resolved chain (camera sensors); identity for tactile
  // "demonstration": true: a human demonstrates with the tool (paper 2, sec. IV); no robot hand
  // holds it, so the chain is optional and camera_from_hand is identity unless given.
  bool demonstration = false;
  bool has_hand_pose = true;  // false for tactile frames and demonstration frames without a chain
  ToolPrior tool;             // dataset's prior merged with the frame's override
  std::vector<double> joint_positions_rad;
  std::optional<Eigen::Vector3d> target_in_camera;
  std::optional<Eigen::Vector3d> contact_in_camera;
  std::optional<Eigen::Vector3d> effector_in_camera;
  std::map<std::string, std::vector<double>> tactile;  // tactile sensor name -> readings
  std::vector<double> action;
};

struct Manifest {
  std::string name;
  std::string description;
  std::string base_frame = "base";
  std::string hand_frame = "hand";
  std::vector<HandShape> hand_shapes;  // robot.hand_shapes; empty when not given
  ToolPrior tool;
  std::map<std::string, Sensor> sensors;
  std::vector<Frame> frames;

  const Sensor& SensorOf(const Frame& frame) const { return sensors.at(frame.sensor); }
  // Distinct grasp ids in order of first appearance ("" for the single default grasp).
  std::vector<std::string> GraspIds() const;
};

// Tolerance for a frame that gives camera_from_hand and the chain through the base: both must agree
// (max matrix entry difference), otherwise the manifest is ambiguous.
inline constexpr double kChainAgreementTolerance = 1e-6;

// Throws InputError(file, JSON pointer, reason) on the first violation. `file` names the manifest.
Manifest ParseManifest(const nlohmann::json& document, const std::string& file);

// Reads `dataset_dir`/dataset.json (refusing files over kMaxJsonBytes before reading) and parses
// it.
Manifest ReadManifest(const std::string& dataset_dir);

// Why `relative` is not an acceptable dataset path (empty, absolute, backslash, escapes the dataset
// with ".."), or nullopt. Lexical only; symlinks are checked when files are opened.
std::optional<std::string> CheckRelativePath(const std::string& relative);

}  // namespace toolframe::dataset
