// `toolframe dataset from-video --video F --out D`: a recorded video (any container OpenCV's
// videoio reads) as a mono dataset in the contract's layout, every frame a demonstration (no hand
// pose), with a nominal pinhole calibration unless one is given (docs/motion-tip.md, "Real video").
#pragma once

#include <ostream>
#include <string>

namespace toolframe::cli {

struct FromVideoOptions {
  std::string video;
  std::string out_dir;
  std::string calibration;  // a mono calibration YAML to copy; "" = nominal (f = image width)
  int every = 1;            // keep every N-th frame
  int max_frames = 0;       // 0 = all
  int jpeg_quality = 95;
  std::string name;  // "" = the video's file stem
};
// kExitOk; kExitBadInput for a missing, unreadable or empty video, bad options, or an output
// folder that exists and is not empty (nothing is written then: a temporary folder is renamed).
int RunFromVideo(const FromVideoOptions& options, std::ostream& out, std::ostream& err);

}  // namespace toolframe::cli
