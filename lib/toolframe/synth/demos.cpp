#include "toolframe/synth/demos.h"

#include <stdexcept>

#include "toolframe/synth/flap_depth.h"
#include "toolframe/synth/motion_tip.h"

namespace toolframe::synth {
namespace {

// JPEG quality 85 for the colour images: the three datasets total about 7 MB in the repository
// (the noisy 16-bit depth PNGs of flap-demo are most of it and do not compress further).
constexpr int kDemoJpegQuality = 85;

StereoTipOptions StereoDrillDemo() {
  StereoTipOptions o;
  o.name = "stereo-drill-demo";
  o.count = 20;  // trials, one grasp each; the default 20 % of negatives
  o.seed = 1;
  o.image_format = "jpg";
  o.jpeg_quality = kDemoJpegQuality;
  return o;
}

MotionTipOptions MotionDrillDemo() {
  MotionTipOptions o;
  o.name = "motion-drill-demo";
  o.count = 1;
  o.frames = 36;  // 1.2 s at 30 fps
  o.seed = 1;
  o.image_format = "jpg";
  o.jpeg_quality = kDemoJpegQuality;
  return o;
}

FlapDepthOptions FlapDemo() {
  FlapDepthOptions o;
  o.name = "flap-demo";
  o.count = 1;
  o.frames = 20;  // 0 to 110 degrees in 5.8 degree steps, through the edge-on phase
  o.seed = 1;
  o.image_format = "jpg";
  o.jpeg_quality = kDemoJpegQuality;
  return o;
}

}  // namespace

std::vector<DemoDataset> DemoDatasets() {
  return {
      {"stereo-drill-demo",
       "toolframe synth stereo-tip --name stereo-drill-demo --count 20 --seed 1 "
       "--image-format jpg --jpeg-quality 85"},
      {"motion-drill-demo",
       "toolframe synth motion-tip --name motion-drill-demo --count 1 --frames 36 --seed 1 "
       "--image-format jpg --jpeg-quality 85"},
      {"flap-demo",
       "toolframe synth flap-depth --name flap-demo --count 1 --frames 20 --seed 1 "
       "--image-format jpg --jpeg-quality 85"},
  };
}

SynthSummary WriteDemoDataset(const std::string& name, const std::filesystem::path& out_dir,
                              const std::filesystem::path& assets_dir) {
  if (name == "stereo-drill-demo") {
    StereoTipOptions o = StereoDrillDemo();
    o.assets_dir = assets_dir;
    return WriteStereoTipDataset(o, out_dir);
  }
  if (name == "motion-drill-demo") {
    MotionTipOptions o = MotionDrillDemo();
    o.assets_dir = assets_dir;
    return WriteMotionTipDataset(o, out_dir);
  }
  if (name == "flap-demo") {
    FlapDepthOptions o = FlapDemo();
    o.assets_dir = assets_dir;
    return WriteFlapDepthDataset(o, out_dir);
  }
  throw std::invalid_argument("--only: no demo dataset named \"" + name +
                              "\" (stereo-drill-demo, motion-drill-demo, flap-demo)");
}

}  // namespace toolframe::synth
