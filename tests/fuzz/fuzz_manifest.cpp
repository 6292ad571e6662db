// Fuzzes the manifest parser: JSON text -> strict parse -> ParseManifest (and the truth parser).
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string_view>

#include "toolframe/core/error.h"
#include "toolframe/core/json.h"
#include "toolframe/dataset/manifest.h"
#include "toolframe/dataset/truth.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const nlohmann::json document = toolframe::ParseJsonStrict(text, "dataset.json");
    try {
      toolframe::dataset::ParseManifest(document, "dataset.json");
    } catch (const toolframe::InputError&) {
    }
    toolframe::dataset::ParseTruth(document, "truth.json");
  } catch (const toolframe::InputError&) {
  }
  return 0;
}
