// The stereo-tip detector's speed per 640x480 pair on one thread (the embedded demo dataset), and
// the disparity stage's accuracy on Middlebury pairs with ground truth (bad-pixel rates as
// counters) for the SGBM settings compared in docs/stereo-tip.md. Run by hand: scripts/bench.sh.
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "toolframe/dataset/dataset.h"
#include "toolframe/stereo_tip/detector.h"
#include "toolframe/stereo_tip/stages.h"

namespace {

const std::string kRoot = TOOLFRAME_SOURCE_DIR "/datasets";

void BM_DetectDemoPairs(benchmark::State& state) {
  cv::setNumThreads(1);  // one thread: OpenCV's own parallel loops off too
  const toolframe::dataset::Dataset data =
      toolframe::dataset::Dataset::Open(kRoot + "/stereo-drill-demo");
  toolframe::stereo_tip::DetectorOptions options;
  options.levelset = state.range(0) != 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(toolframe::stereo_tip::DetectAll(data, options));
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(data.size()));
  state.SetLabel(options.levelset ? "pairs, with the level set" : "pairs (defaults)");
}
BENCHMARK(BM_DetectDemoPairs)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(3.0);

struct Scene {
  cv::Mat1b left, right;
  cv::Mat1f truth;  // px, NaN = unknown or occluded
  int max_disparity;
};

Scene Load(int which) {
  Scene s;
  const std::string m = kRoot + "/third_party/middlebury/";
  if (which == 0) {
    s.left = cv::imread(m + "left/tsukuba.bmp", cv::IMREAD_GRAYSCALE);
    s.right = cv::imread(m + "right/tsukuba.bmp", cv::IMREAD_GRAYSCALE);
    cv::Mat1b gt = cv::imread(m + "groundtruth/tsukuba_disparity_x16.bmp", cv::IMREAD_GRAYSCALE);
    s.truth = cv::Mat1f(gt.size());
    for (int y = 0; y < gt.rows; ++y)
      for (int x = 0; x < gt.cols; ++x)
        s.truth(y, x) = gt(y, x) ? gt(y, x) / 16.0f : std::numeric_limits<float>::quiet_NaN();
    s.max_disparity = 16;
  } else {
    s.left = cv::imread(m + "left/cones.tif", cv::IMREAD_GRAYSCALE);
    s.right = cv::imread(m + "right/cones.tif", cv::IMREAD_GRAYSCALE);
    s.truth = cv::imread(m + "groundtruth/cones_disparity.tif", cv::IMREAD_UNCHANGED);
    const cv::Mat1b visible =
        cv::imread(m + "groundtruth/cones_occlusion.png", cv::IMREAD_GRAYSCALE);
    for (int y = 0; y < s.truth.rows; ++y)
      for (int x = 0; x < s.truth.cols; ++x)
        if (!(s.truth(y, x) > 0) || !visible(y, x))
          s.truth(y, x) = std::numeric_limits<float>::quiet_NaN();
    s.max_disparity = 64;
  }
  return s;
}

// Args: scene (0 tsukuba, 1 cones), block size, P2 factor.
void BM_SgbmMiddlebury(benchmark::State& state) {
  cv::setNumThreads(1);
  const Scene s = Load(static_cast<int>(state.range(0)));
  toolframe::stereo_tip::DisparityOptions o;
  o.block_size = static_cast<int>(state.range(1));
  o.p2_per_channel_px = static_cast<int>(state.range(2));
  const cv::Rect all(0, 0, s.left.cols, s.left.rows);
  cv::Mat1f d;
  for (auto _ : state)
    d = toolframe::stereo_tip::ComputeDisparity(s.left, s.right, all, 0, s.max_disparity, o);
  // Over pixels with ground truth (non-occluded for cones) and away from the left border SGBM
  // cannot match: the share without a disparity, and with one off by more than 1 and 2 px.
  int n = 0, missing = 0, bad1 = 0, bad2 = 0;
  for (int y = 0; y < d.rows; ++y) {
    for (int x = s.max_disparity; x < d.cols; ++x) {
      const float t = s.truth(y, x);
      if (std::isnan(t)) continue;
      ++n;
      if (std::isnan(d(y, x))) {
        ++missing;
        continue;
      }
      const float e = std::abs(d(y, x) - t);
      bad1 += e > 1.0f;
      bad2 += e > 2.0f;
    }
  }
  state.counters["missing_pct"] = 100.0 * missing / n;
  state.counters["bad1_pct"] = 100.0 * bad1 / std::max(1, n - missing);
  state.counters["bad2_pct"] = 100.0 * bad2 / std::max(1, n - missing);
  state.SetLabel(state.range(0) == 0 ? "tsukuba" : "cones");
}
BENCHMARK(BM_SgbmMiddlebury)
    ->ArgsProduct({{0, 1}, {3, 5, 7}, {12, 32}})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
