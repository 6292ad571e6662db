#include <iomanip>

#include "toolframe/cli/app.h"
#include "toolframe/cli/commands.h"
#include "toolframe/core/error.h"
#include "toolframe/tool/tool_file.h"

namespace toolframe::cli {

int RunToolValidate(const ToolValidateOptions& options, std::ostream& out, std::ostream& err) {
  tool::ToolFile file;
  try {
    file = tool::ReadToolFile(options.tool_file);
  } catch (const InputError& e) {
    err << "error: " << e.what() << "\n";
    return kExitBadInput;
  }
  for (const std::string& warning : file.warnings) err << "warning: " << warning << "\n";
  if (options.json) {
    out << tool::SerializeToolFile(file);
    return kExitOk;
  }
  out << "valid: " << options.tool_file << ": " << file.tools.size() << " tool frame"
      << (file.tools.size() == 1 ? "" : "s") << "\n";
  for (const tool::ToolFrame& t : file.tools) {
    const Eigen::Vector3d& p = t.parent_from_child.translation;
    const double angle_deg = Eigen::AngleAxisd(t.parent_from_child.rotation).angle() * 180.0 / M_PI;
    out << "  " << t.name << (t.grasp ? " [grasp " + *t.grasp + "]" : "") << ": " << t.parent_frame
        << " <- " << t.child_frame << std::fixed << std::setprecision(4) << ", translation_m ["
        << p.x() << ", " << p.y() << ", " << p.z() << "], rotation " << std::setprecision(2)
        << angle_deg << " deg, "
        << (t.quality.usable ? "usable" : "NOT usable (" + t.quality.reason + ")") << ", "
        << t.quality.views_used << " views used, method " << t.provenance.method;
    if (!t.joints.empty()) out << ", " << t.joints.size() << " joint(s)";
    out << std::defaultfloat << "\n";
  }
  return kExitOk;
}

}  // namespace toolframe::cli
