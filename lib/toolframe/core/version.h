// The toolkit's version, written into every tool file's provenance.
#pragma once

#include <string_view>

namespace toolframe {
std::string_view ToolkitVersion();
}  // namespace toolframe
