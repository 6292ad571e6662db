// Fuzzes the tool-file reader; whatever it accepts must serialise and read back to the same file.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "toolframe/core/error.h"
#include "toolframe/tool/tool_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  toolframe::tool::ToolFile file;
  try {
    file = toolframe::tool::ParseToolFile(text, "tool.json");
  } catch (const toolframe::InputError&) {
    return 0;
  }
  // Accepted input: the writer must accept it too, and its output must parse to the same text
  // again.
  const std::string written = toolframe::tool::SerializeToolFile(file);
  const std::string rewritten =
      toolframe::tool::SerializeToolFile(toolframe::tool::ParseToolFile(written, "rewritten.json"));
  if (written != rewritten) std::abort();
  return 0;
}
