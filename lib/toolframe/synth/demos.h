// The small demo datasets embedded in the repository (datasets/<name>/), defined once here so that
// `toolframe synth demos` (scripts/make_demo_datasets.sh) and the test that checks the committed
// copies regenerate exactly the same thing (docs/synth.md, "Embedded demo datasets").
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "toolframe/synth/stereo_tip.h"

namespace toolframe::synth {

struct DemoDataset {
  std::string name;     // the folder under datasets/ and the manifest's name
  std::string command;  // the equivalent `toolframe synth ...` command line (documentation)
};

// stereo-drill-demo, motion-drill-demo, flap-demo.
std::vector<DemoDataset> DemoDatasets();

// Writes demo `name` into `out_dir` (which must not exist or be empty); `assets_dir` as in the
// scene options. Throws std::invalid_argument for an unknown name.
SynthSummary WriteDemoDataset(const std::string& name, const std::filesystem::path& out_dir,
                              const std::filesystem::path& assets_dir = {});

}  // namespace toolframe::synth
