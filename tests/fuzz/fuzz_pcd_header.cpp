// Fuzzes the PCD header gatekeeper that protects PCL's reader from malformed files.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "toolframe/core/error.h"
#include "toolframe/dataset/cloud.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    toolframe::dataset::ParsePcdHeader(std::string_view(reinterpret_cast<const char*>(data), size),
                                       "f.pcd");
  } catch (const toolframe::InputError&) {
  }
  return 0;
}
