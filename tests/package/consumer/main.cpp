// A program outside the toolframe tree, built against the installed package.
#include <toolframe/core/error.h>
#include <toolframe/dataset/manifest.h>
#include <toolframe/tool/tool_file.h>

#include <iostream>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  try {
    const toolframe::tool::ToolFile file = toolframe::tool::ReadToolFile(argv[1]);
    const toolframe::tool::ToolFrame& t = file.tools.at(0);
    const Eigen::Vector3d& p = t.parent_from_child.translation;
    std::cout << t.name << " " << t.parent_frame << "->" << t.child_frame << " " << p.x() << " "
              << p.y() << " " << p.z() << " (" << toolframe::dataset::kDatasetFormat << ")\n";
  } catch (const toolframe::InputError& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  return 0;
}
