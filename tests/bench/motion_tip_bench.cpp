// The motion-tip detector's per-frame cost on the embedded demo sequence (640x480), one thread,
// with the per-stage split as counters. Images are decoded before timing (the toolframe binary
// decodes each once per run, 2-3 ms for a 640x480 JPEG); edges are found once per frame.:
// `toolframe_motion_tip_bench` (scripts/bench.sh).
#include <benchmark/benchmark.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "toolframe/core/allocator.h"
#include "toolframe/dataset/dataset.h"
#include "toolframe/dataset/images.h"
#include "toolframe/motion_tip/stages.h"

namespace {

// The binary's allocator policy (toolframe/core/allocator.h), so the benchmark measures what the
// toolframe binary does.
const bool kKeptFreedMemory = (toolframe::KeepFreedMemory(), true);

using namespace toolframe;  // NOLINT(google-build-using-namespace): a benchmark file

void BM_MotionTipFrame(benchmark::State& state) {
  const dataset::Dataset data = dataset::Dataset::Open(std::filesystem::path(TOOLFRAME_SOURCE_DIR) /
                                                       "datasets" / "motion-drill-demo");
  std::vector<cv::Mat1b> frames;
  std::vector<cv::Mat3b> colour;
  for (std::size_t i = 0; i < 8; ++i) {
    colour.push_back(dataset::LoadImage(data, data.frame(i), "image", cv::IMREAD_COLOR));
    cv::Mat1b grey;
    cv::cvtColor(colour.back(), grey, cv::COLOR_BGR2GRAY);
    frames.push_back(grey);
  }
  motion_tip::DetectorOptions o;
  o.motion.method = state.range(0) == 0 ? "block" : "lk";
  o.motion.static_either_neighbour = state.range(1) != 0;  // before:0 measures the gate without it
  o.edges.colour = state.range(2) != 0;                    // the gradients from the colour image
  auto prepare = [&](std::size_t i) {
    return motion_tip::PrepareEdges(frames[i], o.edges, &colour[i]);
  };
  double edges = 0, motion = 0, affine = 0, interest = 0;
  std::size_t k = 0;
  motion_tip::EdgeImage previous, last;  // the frame before's and this frame's, kept
  int last_index = -1;
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  for (auto _ : state) {
    // Frames 1..6 paired with the next, with the one before for the static gate (DetectAll's
    // pairing of a frame inside its sequence).
    const std::size_t i_before = k % 6, i_a = k % 6 + 1, i_b = k % 6 + 2;
    const cv::Mat1b& a = frames[i_a];
    ++k;
    const auto t0 = Clock::now();
    // As DetectAll does, each frame's edges are found once: this frame's were the previous
    // iteration's partner's (except where the cycle wraps round), and the frame before's smoothed
    // image is the one found with its edges.
    const int ia = static_cast<int>((k - 1) % 6) + 1;
    if (last_index != ia) {
      previous = prepare(i_before);
      last = prepare(i_a);
    }
    const motion_tip::EdgeImage ea = last;
    const motion_tip::EdgeImage eb = prepare(i_b);
    const auto t1 = Clock::now();
    const cv::Mat1b other = o.motion.method == "block" && o.motion.static_either_neighbour
                                ? previous.smoothed
                                : cv::Mat1b();
    previous = ea;
    last = eb;
    last_index = ia + 1;
    std::vector<motion_tip::EdgeMotion> m =
        o.motion.method == "lk" ? motion_tip::TrackEdges(ea, eb, o.motion, o.edges.max_edges)
                                : motion_tip::MatchEdges(ea, eb, o.motion, o.edges.max_edges,
                                                         other.empty() ? nullptr : &other);
    const auto t2 = Clock::now();
    const motion_tip::GlobalMotion g = motion_tip::FitGlobalMotion(m, o.motion);
    if (o.motion.method == "block") motion_tip::RecheckAgainstModel(ea, eb, g, o.motion, &m);
    const std::vector<double> w = motion_tip::MotionWeights(m, g, o.motion);
    const auto t3 = Clock::now();
    // The pool DetectAll asks for in a robot frame (the hand exclusion and the distal choice
    // then pick from it).
    benchmark::DoNotOptimize(motion_tip::InterestPoints(m, w, a.size(), o.interest, 201));
    const auto t4 = Clock::now();
    edges += ms(t0, t1);
    motion += ms(t1, t2);
    affine += ms(t2, t3);
    interest += ms(t3, t4);
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["edges_ms"] = edges / n;
  state.counters["motion_ms"] = motion / n;
  state.counters["affine_weights_ms"] = affine / n;
  state.counters["interest_ms"] = interest / n;
}
BENCHMARK(BM_MotionTipFrame)
    ->Args({0, 1, 0})
    ->Args({0, 1, 1})
    ->Args({0, 0, 0})
    ->Args({1, 0, 0})
    ->ArgNames({"lk", "before", "colour"})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
