// The simulated scene of `toolframe sim` (MuJoCo 2.2): robots/kuka_lwr4.xml with the held tool
// inserted at the flange (the TRUE grasp: a capsule to the tip and a "tip" site), an obstacle
// sphere and a target site in the world. MuJoCo's headers stay in the .cpp files.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>

#include "toolframe/control/arm.h"

struct mjModel_;
struct mjData_;

namespace toolframe::sim {

struct SceneSpec {
  std::filesystem::path robots_dir;  // empty: the source tree's robots/
  control::Pose palm_from_tip;
  double tool_mass_kg = 0.5;
  Eigen::Vector3d obstacle_centre = Eigen::Vector3d::Zero();
  double obstacle_radius_m = 0;  // 0: no obstacle
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  // A block whose top face (at this height, centred under the target) the bit's point touches:
  // the only contact pair of the scene (the tip's 3 mm sphere and the block).
  std::optional<double> block_top_z;
  // When not empty: the flange's body XML instead of the tool above (sim contact's tactile
  // array), and more XML for the world body (its objects).
  std::string flange_xml;
  std::string world_xml;
};

// Numbers and vectors for MJCF attributes (12 significant digits).
std::string XmlNumber(double x);
std::string XmlVector(const Eigen::Vector3d& v);

// A MuJoCo model from MJCF text (MuJoCo 2.2 loads models from files only: the text goes through a
// temporary file, unique per call). Throws InputError naming `source` and MuJoCo's message.
mjModel_* LoadModelFromXml(const std::string& xml, const std::string& source);

// The robots/ folder of the source tree this binary was built from.
std::filesystem::path DefaultRobotsDir();

class Scene {
 public:
  // Throws InputError naming the model file and MuJoCo's message.
  explicit Scene(const SceneSpec& spec);
  ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;
  mjModel_* model() const { return model_; }
  mjData_* data() const { return data_; }

 private:
  mjModel_* model_ = nullptr;
  mjData_* data_ = nullptr;
};

}  // namespace toolframe::sim
