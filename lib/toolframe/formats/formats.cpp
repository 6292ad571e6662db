#include "toolframe/formats/formats.h"

#include <cmath>

#include "toolframe/core/error.h"
#include "toolframe/formats/writers.h"

namespace toolframe::formats {

const std::vector<Format>& Formats() {
  static const std::vector<Format> formats = {
      {"kuka", "KUKA KRL: TOOL_DATA[n], TOOL_NAME[n,] (and LOAD_DATA[n]) for $config.dat", ".dat",
       "mm 4, deg 5", &internal::WriteKuka, &internal::ReadKuka},
      {"abb", "ABB RAPID: PERS tooldata (quaternion scalar first)", ".mod", "mm 4, quaternion 8",
       &internal::WriteAbb, &internal::ReadAbb},
      {"ur", "Universal Robots URScript: set_tcp(p[x,y,z,rx,ry,rz]) (metres, rotation vector)",
       ".script", "m 8, rad 8", &internal::WriteUr, &internal::ReadUr},
      {"fanuc", "FANUC TP program (LS): UTOOL[n] from a position register X,Y,Z,W,P,R", ".ls",
       "mm 4, deg 5", &internal::WriteFanuc, &internal::ReadFanuc},
      {"yaskawa", "Yaskawa Motoman TOOL.CND entry (X,Y,Z,Rx,Ry,Rz)", ".cnd", "mm 4, deg 5",
       &internal::WriteYaskawa, &internal::ReadYaskawa},
      {"staubli", "Staubli VAL3 tool data (.dtx Data element, x,y,z,rx,ry,rz)", ".dtx",
       "mm 4, deg 5", &internal::WriteStaubli, &internal::ReadStaubli},
      {"urdf", "URDF fixed joint with <origin xyz rpy> and the tool link", ".urdf", "m 9, rad 9",
       &internal::WriteUrdf, &internal::ReadUrdf},
      {"ros2", "ROS 2 tf2_ros static_transform_publisher command (--x .. --qx ..)", ".sh",
       "m 9, quaternion 9", &internal::WriteRos2Command, &internal::ReadRos2Command},
      {"ros2-launch", "ROS 2 YAML launch file starting static_transform_publisher", ".launch.yaml",
       "m 9, quaternion 9", &internal::WriteRos2Launch, &internal::ReadRos2Launch},
      {"json", "plain JSON: translation_m, quaternion_xyzw, matrix_row_major", ".json",
       "shortest round-trip (17 significant digits)", &internal::WriteJson, &internal::ReadJson},
      {"yaml", "plain YAML: translation_m, quaternion_xyzw, matrix_row_major", ".yaml",
       "shortest round-trip (17 significant digits)", &internal::WriteYaml, &internal::ReadYaml},
  };
  return formats;
}

const Format* FindFormat(std::string_view name) {
  for (const Format& format : Formats()) {
    if (format.name == name) return &format;
  }
  return nullptr;
}

ExportResult Export(const Format& format, const tool::ToolFrame& tool,
                    const ExportOptions& options) {
  tool::ToolFrame effective = tool;
  std::vector<std::string> warnings;
  if (options.mount) {
    const tool::ToolFrame& mount = *options.mount;
    if (mount.child_frame != tool.parent_frame) {
      throw ExportError("the mount's child frame \"" + mount.child_frame +
                        "\" is not the tool's parent frame \"" + tool.parent_frame +
                        "\": flange_from_parent * parent_from_child needs the names to cancel");
    }
    effective.parent_frame = mount.parent_frame;
    effective.parent_from_child = mount.parent_from_child * tool.parent_from_child;
    for (tool::Joint& joint : effective.joints) {  // axis and point are in the parent frame
      joint.axis_in_parent = mount.parent_from_child.rotation * joint.axis_in_parent;
      joint.point_in_parent_m = mount.parent_from_child * joint.point_in_parent_m;
    }
  }
  if (!(effective.parent_from_child.translation.cwiseAbs().maxCoeff() <= tool::kMaxCoordinateM)) {
    throw ExportError("the translation is beyond " + std::to_string(tool::kMaxCoordinateM) +
                      " m: not a tool frame");
  }
  if (!effective.joints.empty() && format.name != "urdf") {  // URDF writes the joints too
    warnings.push_back("the tool has " + std::to_string(effective.joints.size()) +
                       " joint(s): only the rigid frame parent_from_child is exported");
  }
  ExportResult result = format.write(effective, options);
  warnings.insert(warnings.end(), result.warnings.begin(), result.warnings.end());
  result.warnings = std::move(warnings);
  return result;
}

ImportedTool Import(const Format& format, std::string_view text, const std::string& file_name,
                    const ImportOptions& options) {
  ImportedTool tool = format.read(text, file_name, options);
  const Eigen::Vector3d& t = tool.parent_from_child.translation;
  if (!(t.cwiseAbs().maxCoeff() <= tool::kMaxCoordinateM)) {
    throw InputError(file_name, "",
                     "the translation (" + std::to_string(t.x()) + ", " + std::to_string(t.y()) +
                         ", " + std::to_string(t.z()) + ") m is beyond 1000 m: a unit error?");
  }
  if (tool.mass_kg && !(std::isfinite(*tool.mass_kg) && *tool.mass_kg > 0.0)) tool.mass_kg.reset();
  if (tool.cog_in_parent_m &&
      !(tool.cog_in_parent_m->cwiseAbs().maxCoeff() <= tool::kMaxCoordinateM)) {
    throw InputError(file_name, "", "the centre of gravity is beyond 1000 m");
  }
  return tool;
}

}  // namespace toolframe::formats
