#include "toolframe/sim/scene.h"

#include <mujoco/mujoco.h>
#include <unistd.h>

#include <atomic>
#include <fstream>
#include <sstream>
#include <string>

#include "toolframe/core/atomic_file.h"
#include "toolframe/core/error.h"

namespace toolframe::sim {

mjModel_* LoadModelFromXml(const std::string& xml, const std::string& source) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path temp =
      std::filesystem::temp_directory_path() /
      ("toolframe-scene-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".xml");
  WriteFileAtomic(temp, xml);
  char error[1000] = "";
  mjModel* model = mj_loadXML(temp.string().c_str(), nullptr, error, sizeof(error));
  std::error_code ignored;
  std::filesystem::remove(temp, ignored);
  if (!model) throw InputError(source, "", std::string("MuJoCo: ") + error);
  return model;
}

std::string XmlNumber(double x) {
  std::ostringstream s;
  s.precision(12);
  s << x;
  return s.str();
}

std::string XmlVector(const Eigen::Vector3d& v) {
  return XmlNumber(v.x()) + " " + XmlNumber(v.y()) + " " + XmlNumber(v.z());
}

std::filesystem::path DefaultRobotsDir() {
  return std::filesystem::path(TOOLFRAME_SOURCE_DIR) / "robots";
}

Scene::Scene(const SceneSpec& spec) {
  const std::filesystem::path dir = spec.robots_dir.empty() ? DefaultRobotsDir() : spec.robots_dir;
  const std::filesystem::path file = dir / "kuka_lwr4.xml";
  std::ifstream in(file);
  if (!in) throw InputError(file.string(), "", "cannot be read");
  std::stringstream buffer;
  buffer << in.rdbuf();
  std::string xml = buffer.str();
  const std::string marker = "<!-- tool: toolframe sim inserts the held tool here -->";
  const std::size_t at = xml.find(marker);
  if (at == std::string::npos)
    throw InputError(file.string(), "", "no tool marker (\"" + marker + "\") in the flange body");
  const Eigen::Vector3d tip = spec.palm_from_tip.translation;
  const Eigen::Matrix3d& r = spec.palm_from_tip.rotation;
  std::string tool =
      "<body name=\"tool\"><inertial pos=\"" + XmlVector(0.5 * tip) + "\" mass=\"" +
      XmlNumber(spec.tool_mass_kg) + "\" diaginertia=\"0.001 0.001 0.001\"/>" +
      "<geom type=\"capsule\" fromto=\"0 0 0 " + XmlVector(tip) +
      "\" size=\"0.015\" contype=\"0\" conaffinity=\"0\" rgba=\"0.3 0.3 0.35 1\"/>" +
      (spec.block_top_z ? "<geom name=\"tip\" type=\"sphere\" pos=\"" + XmlVector(tip) +
                              "\" size=\"0.003\" contype=\"1\" conaffinity=\"1\"/>"
                        : std::string()) +
      "<site name=\"tip\" pos=\"" + XmlVector(tip) + "\" xyaxes=\"" + XmlVector(r.col(0)) + " " +
      XmlVector(r.col(1)) + "\"/></body>";
  xml.replace(at, marker.size(), spec.flange_xml.empty() ? tool : spec.flange_xml);
  std::string world = "<site name=\"target\" pos=\"" + XmlVector(spec.target) +
                      "\" size=\"0.01\" rgba=\"0 0.8 0 1\"/>";
  if (spec.obstacle_radius_m > 0)
    world += "<geom name=\"obstacle\" type=\"sphere\" pos=\"" + XmlVector(spec.obstacle_centre) +
             "\" size=\"" + XmlNumber(spec.obstacle_radius_m) +
             "\" contype=\"0\" conaffinity=\"0\" rgba=\"0.8 0.1 0.1 1\"/>";
  if (spec.block_top_z) {
    const Eigen::Vector3d c(spec.target.x(), spec.target.y(), *spec.block_top_z - 0.05);
    world += "<geom name=\"block\" type=\"box\" pos=\"" + XmlVector(c) +
             "\" size=\"0.15 0.15 0.05\" contype=\"1\" conaffinity=\"1\" rgba=\"0.6 0.5 0.3 1\"/>";
  }
  world += spec.world_xml;
  const std::size_t end = xml.find("</worldbody>");
  if (end == std::string::npos) throw InputError(file.string(), "", "no </worldbody>");
  xml.insert(end, world);
  model_ = LoadModelFromXml(xml, file.string());
  data_ = mj_makeData(model_);
}

Scene::~Scene() {
  if (data_) mj_deleteData(data_);
  if (model_) mj_deleteModel(model_);
}

}  // namespace toolframe::sim
