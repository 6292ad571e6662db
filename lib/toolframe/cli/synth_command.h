// `toolframe synth <kind>`: synthetic recorded datasets with truth.json (docs/synth.md).
#pragma once

#include <ostream>
#include <string>

#include "toolframe/synth/flap_depth.h"
#include "toolframe/synth/motion_tip.h"
#include "toolframe/synth/stereo_tip.h"

namespace toolframe::cli {

struct SynthStereoTipCommand {
  synth::StereoTipOptions options;
  std::string out_dir;
};
// Writes the dataset, prints "wrote DIR: N frames (M with a visible tip)". Exit 2 for bad options
// or an output folder that exists and is not empty, 1 when rendering is impossible (no OpenGL).
int RunSynthStereoTip(const SynthStereoTipCommand& command, std::ostream& out, std::ostream& err);

struct SynthMotionTipCommand {
  synth::MotionTipOptions options;
  std::string out_dir;
};
int RunSynthMotionTip(const SynthMotionTipCommand& command, std::ostream& out, std::ostream& err);

struct SynthFlapDepthCommand {
  synth::FlapDepthOptions options;
  std::string out_dir;
};
// Counts frames with the flap visible as "visible".
int RunSynthFlapDepth(const SynthFlapDepthCommand& command, std::ostream& out, std::ostream& err);

struct SynthDemosCommand {
  std::string out_dir;  // ROOT: each demo goes to ROOT/<name>
  std::string only;     // one demo's name, or "" for all
  std::string assets_dir;
};
// The embedded demo datasets (synth/demos.h), one line per dataset as for the scenes.
int RunSynthDemos(const SynthDemosCommand& command, std::ostream& out, std::ostream& err);

}  // namespace toolframe::cli
