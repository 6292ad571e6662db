// URDF: a fixed joint <origin xyz="x y z" rpy="roll pitch yaw"/> (metres; radians about the fixed
// axes x, then y, then z: R = Rz(yaw) Ry(pitch) Rx(roll)), with the tool link as its child.
#include <tinyxml2.h>

#include <cmath>
#include <sstream>

#include "toolframe/core/error.h"
#include "toolframe/formats/text_util.h"
#include "toolframe/formats/writers.h"

namespace toolframe::formats::internal {
namespace {

constexpr int kDecimals = 9;  // m and rad

// XML attribute text: the characters XML reserves escaped.
std::string XmlEscape(std::string_view s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// An XML comment may not contain "--".
std::string XmlCommentSafe(std::string text) {
  for (std::size_t at = text.find("--"); at != std::string::npos; at = text.find("--", at)) {
    text.replace(at, 2, "- -");
  }
  return text;
}

std::string Line(const tinyxml2::XMLElement* element) {
  return "line " + std::to_string(element->GetLineNum());
}

Eigen::Vector3d Triple(const tinyxml2::XMLElement* element, const char* attribute,
                       const std::string& file_name) {
  const char* value = element->Attribute(attribute);
  if (value == nullptr) return Eigen::Vector3d::Zero();  // URDF: defaults to zero
  std::istringstream in(value);
  std::vector<std::string> tokens;
  for (std::string token; in >> token;) tokens.push_back(token);
  if (tokens.size() != 3) {
    throw InputError(file_name, Line(element),
                     std::string("origin ") + attribute + "=\"" + value + "\" must hold 3 numbers");
  }
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) {
    const std::optional<double> v = ParseNumber(tokens[i]);
    if (!v) {
      throw InputError(
          file_name, Line(element),
          std::string("origin ") + attribute + ": '" + tokens[i] + "' is not a number");
    }
    out[i] = *v;
  }
  return out;
}

void CollectJoints(const tinyxml2::XMLElement* element,
                   std::vector<const tinyxml2::XMLElement*>* joints) {
  for (; element != nullptr; element = element->NextSiblingElement()) {
    if (std::string_view(element->Name()) == "joint") joints->push_back(element);
    CollectJoints(element->FirstChildElement(), joints);
  }
}

std::string LinkOf(const tinyxml2::XMLElement* joint, const char* role,
                   const std::string& file_name) {
  const tinyxml2::XMLElement* e = joint->FirstChildElement(role);
  const char* link = e ? e->Attribute("link") : nullptr;
  if (link == nullptr || *link == '\0') {
    throw InputError(file_name, Line(joint), std::string("joint has no <") + role + " link=...>");
  }
  return link;
}

}  // namespace

ExportResult WriteUrdf(const tool::ToolFrame& tool, const ExportOptions& options) {
  ExportResult result;
  const auto [parent, child] = FramesFor(tool, options);
  const std::string joint = options.name.empty() ? parent + "_to_" + child : options.name;
  const Eigen::Vector3d& t = tool.parent_from_child.translation;
  const Eigen::Vector3d rpy =
      EulerFromMatrix(EulerConvention::kFixedXYZ, tool.parent_from_child.RotationMatrix());
  auto f = [](double v) { return Fixed(v, kDecimals); };
  std::ostringstream out;
  out << "<!--\n"
      << XmlCommentSafe(HeaderComment(
             tool, "  ",
             {"URDF fixed joint: origin xyz in metres, rpy in radians about the fixed axes",
              "x, y, z in turn: R = Rz(yaw) * Ry(pitch) * Rx(roll). Paste inside <robot>."}))
      << "-->\n";
  out << "<joint name=\"" << XmlEscape(joint) << "\" type=\"fixed\">\n"
      << "  <parent link=\"" << XmlEscape(parent) << "\"/>\n"
      << "  <child link=\"" << XmlEscape(child) << "\"/>\n"
      << "  <origin xyz=\"" << f(t.x()) << " " << f(t.y()) << " " << f(t.z()) << "\" rpy=\""
      << f(rpy.x()) << " " << f(rpy.y()) << " " << f(rpy.z()) << "\"/>\n"
      << "</joint>\n"
      << "<link name=\"" << XmlEscape(child) << "\"/>\n";
  // Each joint of an articulated tool (docs/tool-file.md: it moves its own child frame, which at
  // angle 0 coincides with the tool's child frame): a revolute or prismatic joint at the joint's
  // point with the joint's axis (hand-aligned, so the axis is as in the tool file), then a fixed
  // joint to the moved frame; at joint value q the chain gives tool::ParentFromJointChild.
  for (const tool::Joint& j : tool.joints) {
    if (j.type != "revolute" && j.type != "prismatic") continue;
    const std::string axis_link = j.child_frame + "_axis";
    const Rigid3 axis_from_child =
        Rigid3(Eigen::Quaterniond::Identity(), -j.point_in_parent_m) * tool.parent_from_child;
    const Eigen::Vector3d& q = axis_from_child.translation;
    const Eigen::Vector3d qrpy =
        EulerFromMatrix(EulerConvention::kFixedXYZ, axis_from_child.RotationMatrix());
    const Eigen::Vector3d a = j.axis_in_parent.normalized();
    const bool revolute = j.type == "revolute";
    const std::pair<double, double> range = j.range    ? *j.range
                                            : revolute ? std::make_pair(-M_PI, M_PI)
                                                       : std::make_pair(-1.0, 1.0);
    out << "<!-- " << j.type << " joint \"" << XmlCommentSafe(j.child_frame) << "\" measured at "
        << (revolute ? f(j.angle_rad) + " rad" : f(j.position_m) + " m")
        << "; URDF has no joint value: give it in joint_states. Passive (effort and velocity 0). "
           "-->\n"
        << "<joint name=\"" << XmlEscape(parent + "_to_" + axis_link) << "\" type=\"" << j.type
        << "\">\n"
        << "  <parent link=\"" << XmlEscape(parent) << "\"/>\n"
        << "  <child link=\"" << XmlEscape(axis_link) << "\"/>\n"
        << "  <origin xyz=\"" << f(j.point_in_parent_m.x()) << " " << f(j.point_in_parent_m.y())
        << " " << f(j.point_in_parent_m.z()) << "\" rpy=\"0 0 0\"/>\n"
        << "  <axis xyz=\"" << f(a.x()) << " " << f(a.y()) << " " << f(a.z()) << "\"/>\n"
        << "  <limit lower=\"" << f(range.first) << "\" upper=\"" << f(range.second)
        << "\" effort=\"0\" velocity=\"0\"/>\n"
        << "</joint>\n"
        << "<link name=\"" << XmlEscape(axis_link) << "\"/>\n"
        << "<joint name=\"" << XmlEscape(axis_link + "_to_" + j.child_frame)
        << "\" type=\"fixed\">\n"
        << "  <parent link=\"" << XmlEscape(axis_link) << "\"/>\n"
        << "  <child link=\"" << XmlEscape(j.child_frame) << "\"/>\n"
        << "  <origin xyz=\"" << f(q.x()) << " " << f(q.y()) << " " << f(q.z()) << "\" rpy=\""
        << f(qrpy.x()) << " " << f(qrpy.y()) << " " << f(qrpy.z()) << "\"/>\n"
        << "</joint>\n"
        << "<link name=\"" << XmlEscape(j.child_frame) << "\"/>\n";
  }
  result.text = out.str();
  return result;
}

ImportedTool ReadUrdf(std::string_view text, const std::string& file_name,
                      const ImportOptions& options) {
  tinyxml2::XMLDocument document;
  // A pasted snippet has several top-level elements; tinyxml2 accepts that.
  if (document.Parse(text.data(), text.size()) != tinyxml2::XML_SUCCESS) {
    throw InputError(file_name, "line " + std::to_string(document.ErrorLineNum()),
                     std::string("not well-formed XML: ") + document.ErrorName());
  }
  std::vector<const tinyxml2::XMLElement*> joints;
  CollectJoints(document.FirstChildElement(), &joints);
  std::vector<const tinyxml2::XMLElement*> candidates;
  std::string names;
  for (const tinyxml2::XMLElement* joint : joints) {
    const char* name = joint->Attribute("name");
    const std::string joint_name = name ? name : "";
    const char* type = joint->Attribute("type");
    const bool matches =
        !options.name.empty() &&
        (joint_name == options.name || LinkOf(joint, "child", file_name) == options.name);
    if (type == nullptr || std::string_view(type) != "fixed") {
      if (matches) {
        throw InputError(file_name, Line(joint),
                         "joint " + joint_name + " is of type " + (type ? type : "(none)") +
                             ", not fixed: not a rigid tool frame");
      }
      continue;
    }
    names += (names.empty() ? "" : ", ") + joint_name;
    if (options.name.empty() || matches) candidates.push_back(joint);
  }
  if (candidates.empty()) {
    throw InputError(file_name, "",
                     options.name.empty()
                         ? "no <joint type=\"fixed\"> found"
                         : "no fixed joint named " + options.name + " (or with that child link)" +
                               (names.empty() ? "" : "; fixed joints: " + names));
  }
  if (candidates.size() > 1) {
    throw InputError(file_name, "",
                     std::to_string(candidates.size()) + " fixed joints (" + names +
                         "): choose one with --name (joint or child link)");
  }
  const tinyxml2::XMLElement* joint = candidates.front();
  ImportedTool tool;
  tool.name = joint->Attribute("name") ? joint->Attribute("name") : "";
  tool.parent_frame = LinkOf(joint, "parent", file_name);
  tool.child_frame = LinkOf(joint, "child", file_name);
  const tinyxml2::XMLElement* origin = joint->FirstChildElement("origin");
  if (origin != nullptr) {
    const Eigen::Vector3d xyz = Triple(origin, "xyz", file_name);
    const Eigen::Vector3d rpy = Triple(origin, "rpy", file_name);
    tool.parent_from_child = Rigid3(MatrixFromEuler(EulerConvention::kFixedXYZ, rpy), xyz);
  }
  return tool;
}

}  // namespace toolframe::formats::internal
