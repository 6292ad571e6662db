// `toolframe stereo-tip --dataset D --out O`: paper 1's drill-bit detector over a recorded stereo
// dataset; writes O/detections.jsonl, O/tool.json (one tool per grasp) and with --overlays
// O/overlays/<frame>.png (docs/stereo-tip.md).
#pragma once

#include <ostream>
#include <string>

#include "toolframe/stereo_tip/detector.h"

namespace toolframe::cli {

struct StereoTipCommandOptions {
  std::string dataset_dir;
  std::string out_dir;
  bool overlays = false;
  bool json = false;  // print the summary as JSON
  std::string name;   // the tool's name in tool.json; "" = the dataset's tool name, else "tool"
  stereo_tip::DetectorOptions detector;
};

// Exit codes: kExitOk when it ran (whatever it found); kExitBadInput for bad options or an
// unreadable dataset; kExitFailed when no grasp has a usable tool.
int RunStereoTip(const StereoTipCommandOptions& options, std::ostream& out, std::ostream& err);

}  // namespace toolframe::cli
