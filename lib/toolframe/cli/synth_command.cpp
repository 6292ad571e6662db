#include "toolframe/cli/synth_command.h"

#include <stdexcept>

#include "toolframe/cli/app.h"
#include "toolframe/core/error.h"
#include "toolframe/render/renderer.h"
#include "toolframe/synth/demos.h"

namespace toolframe::cli {

namespace {

// Runs `write` and maps its failures to exit codes (the same for every scene).
template <typename Write>
int RunSynth(const std::string& out_dir, const Write& write, const char* visible_what,
             std::ostream& out, std::ostream& err) {
  if (out_dir.empty()) {
    err << "error: --out DIR is required\n";
    return kExitBadInput;
  }
  try {
    const synth::SynthSummary summary = write();
    out << "wrote " << out_dir << ": " << summary.frames << " frames (" << summary.visible
        << " with " << visible_what << ")\n";
    return kExitOk;
  } catch (const std::invalid_argument& e) {
    err << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const InputError& e) {
    err << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const render::RenderError& e) {
    err << "error: rendering: " << e.what() << "\n";
    return kExitFailed;
  }
}

}  // namespace

int RunSynthStereoTip(const SynthStereoTipCommand& command, std::ostream& out, std::ostream& err) {
  return RunSynth(
      command.out_dir,
      [&] { return synth::WriteStereoTipDataset(command.options, command.out_dir); },
      "a visible tip", out, err);
}

int RunSynthMotionTip(const SynthMotionTipCommand& command, std::ostream& out, std::ostream& err) {
  return RunSynth(
      command.out_dir,
      [&] { return synth::WriteMotionTipDataset(command.options, command.out_dir); },
      "a visible tip", out, err);
}

int RunSynthFlapDepth(const SynthFlapDepthCommand& command, std::ostream& out, std::ostream& err) {
  return RunSynth(
      command.out_dir,
      [&] { return synth::WriteFlapDepthDataset(command.options, command.out_dir); },
      "the flap visible", out, err);
}

int RunSynthDemos(const SynthDemosCommand& command, std::ostream& out, std::ostream& err) {
  if (command.out_dir.empty()) {
    err << "error: --out DIR is required\n";
    return kExitBadInput;
  }
  for (const synth::DemoDataset& demo : synth::DemoDatasets()) {
    if (!command.only.empty() && command.only != demo.name) continue;
    const std::string dir = (std::filesystem::path(command.out_dir) / demo.name).string();
    const int code = RunSynth(
        dir, [&] { return synth::WriteDemoDataset(demo.name, dir, command.assets_dir); },
        "a visible tip or flap", out, err);
    if (code != kExitOk) return code;
  }
  return kExitOk;
}

}  // namespace toolframe::cli
