// The flap tracker's per-frame stages (stages.h) on one 640x480 frame of the committed
// datasets/flap-demo (the frame whose true flap angle is nearest 40 degrees), one thread:
// `toolframe_articulation_bench` (scripts/bench.sh prints the medians and the ratio of PCL's k-d
// tree NormalEstimation to the integral-image normals on the same cloud in the same run).
//
//   BM_ToolMask                         region of interest + self-filter + components
//   BM_Normals/<method>                 EstimateNormals on the tool's mask (crop_to_mask true;
//                                       the integral methods at the default 20 px, the k-d tree
//                                       at the default 15 mm)
//   BM_Normals/integral-covariance/whole_frame_toolmask
//                                       crop_to_mask false, the tool's mask: the 640x480 grid
//   BM_Normals/<integral-covariance|kdtree>/whole_frame
//                                       every valid point of the frame (mask all ones): the
//                                       integral image without a crop against the k-d tree
//   BM_HistogramAndSegmentation         BuildNormalHistogram + SegmentParts (default normals)
//   BM_Planes                           FitPlane of every part
//   BM_PerceiveFrame                    the whole per-frame perception of toolframe flap (load too)
//   BM_PerFrame                         normals + histogram + segmentation + planes (the issue's
//                                       target: <= 20 ms per 640x480 frame on one thread), with
//                                       the default normals; /integral-covariance with those
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "toolframe/articulation/flap.h"
#include "toolframe/articulation/stages.h"
#include "toolframe/dataset/cloud.h"
#include "toolframe/dataset/dataset.h"
#include "toolframe/dataset/truth.h"

namespace {

using namespace toolframe;  // NOLINT(google-build-using-namespace): a benchmark file

struct Fixture {
  dataset::Dataset data;
  std::size_t frame_index = 0;
  double angle_deg = 0;
  dataset::OrganizedCloud cloud;
  articulation::CropOptions crop;
  std::vector<std::uint8_t> mask;        // the tool's points
  std::vector<std::uint8_t> all_ones;    // every point
  std::vector<Eigen::Vector3f> normals;  // default options, on `mask`
  std::vector<articulation::Part> parts;
  int tool_points = 0;
  int valid_points = 0;
};

const Fixture& Get() {
  static const Fixture fixture = [] {
    const std::filesystem::path dir =
        std::filesystem::path(TOOLFRAME_SOURCE_DIR) / "datasets" / "flap-demo";
    Fixture f{dataset::Dataset::Open(dir), 0, 0, {}, {}, {}, {}, {}, {}, 0, 0};
    const dataset::Truth truth = dataset::ReadTruth(f.data.truth_path());
    double best = 1e9;
    for (std::size_t i = 0; i < f.data.size(); ++i) {
      const dataset::TruthFrame* t = truth.FindFrame(f.data.frame(i).id);
      if (t == nullptr || !t->hinge) continue;
      const double deg = t->hinge->angle_rad * 180.0 / 3.14159265358979323846;
      if (std::abs(deg - 40.0) < best)
        best = std::abs(deg - 40.0), f.frame_index = i, f.angle_deg = deg;
    }
    const dataset::Frame& frame = f.data.frame(f.frame_index);
    f.cloud = dataset::LoadCloud(f.data, frame);
    f.crop.self_boxes = {{Eigen::Vector3d(-0.05, -0.05, -0.2), Eigen::Vector3d(0.05, 0.05, 0.095)}};
    f.mask = articulation::ToolMask(f.cloud, frame.camera_from_hand, frame.contact_in_camera,
                                    frame.effector_in_camera, f.crop);
    f.all_ones.assign(f.mask.size(), 1);
    f.normals = articulation::EstimateNormals(f.cloud, f.mask, articulation::NormalOptions{});
    const articulation::NormalHistogram h = articulation::BuildNormalHistogram(f.normals, f.mask);
    f.parts = articulation::SegmentParts(f.normals, f.mask, h, articulation::ClusterOptions{});
    f.tool_points = static_cast<int>(std::count(f.mask.begin(), f.mask.end(), std::uint8_t{1}));
    f.valid_points = static_cast<int>(f.cloud.valid_points());
    return f;
  }();
  return fixture;
}

void Describe(benchmark::State& state, const Fixture& f) {
  state.counters["frame"] = static_cast<double>(f.frame_index);
  state.counters["angle_deg"] = f.angle_deg;
  state.counters["tool_points"] = f.tool_points;
}

int CountFinite(const std::vector<Eigen::Vector3f>& normals) {
  return static_cast<int>(std::count_if(normals.begin(), normals.end(),
                                        [](const Eigen::Vector3f& n) { return n.allFinite(); }));
}

void BM_ToolMask(benchmark::State& state) {
  const Fixture& f = Get();
  const dataset::Frame& frame = f.data.frame(f.frame_index);
  for (auto _ : state) {
    benchmark::DoNotOptimize(articulation::ToolMask(f.cloud, frame.camera_from_hand,
                                                    frame.contact_in_camera,
                                                    frame.effector_in_camera, f.crop));
  }
  Describe(state, f);
  state.counters["points"] = f.valid_points;  // the input: every valid point of the frame
}

// `whole_frame`: mask all ones; `crop`: crop_to_mask.
void Normals(benchmark::State& state, articulation::NormalMethod method, bool whole_frame,
             bool crop) {
  const Fixture& f = Get();
  articulation::NormalOptions o;
  o.method = method;
  o.crop_to_mask = crop;
  const std::vector<std::uint8_t>& mask = whole_frame ? f.all_ones : f.mask;
  std::vector<Eigen::Vector3f> normals;
  for (auto _ : state) {
    normals = articulation::EstimateNormals(f.cloud, mask, o);
    benchmark::DoNotOptimize(normals.data());
  }
  Describe(state, f);
  state.counters["points"] = whole_frame ? f.valid_points : f.tool_points;  // input points
  state.counters["normals"] = CountFinite(normals);
}

void BM_HistogramAndSegmentation(benchmark::State& state) {
  const Fixture& f = Get();
  std::size_t parts = 0;
  for (auto _ : state) {
    const articulation::NormalHistogram h = articulation::BuildNormalHistogram(f.normals, f.mask);
    const std::vector<articulation::Part> p =
        articulation::SegmentParts(f.normals, f.mask, h, articulation::ClusterOptions{});
    parts = p.size();
    benchmark::DoNotOptimize(p.data());
  }
  Describe(state, f);
  state.counters["points"] = CountFinite(f.normals);  // the normals histogrammed
  state.counters["parts"] = static_cast<double>(parts);
}

void BM_Planes(benchmark::State& state) {
  const Fixture& f = Get();
  std::size_t points = 0;
  for (const articulation::Part& p : f.parts) points += p.points.size();
  for (auto _ : state) {
    for (const articulation::Part& p : f.parts) {
      benchmark::DoNotOptimize(articulation::FitPlane(f.cloud, p.points));
    }
  }
  Describe(state, f);
  state.counters["points"] = static_cast<double>(points);  // the parts' points
  state.counters["parts"] = static_cast<double>(f.parts.size());
}

void PerFrame(benchmark::State& state, const articulation::NormalOptions& options) {
  const Fixture& f = Get();
  std::size_t planes = 0;
  for (auto _ : state) {
    const std::vector<Eigen::Vector3f> normals =
        articulation::EstimateNormals(f.cloud, f.mask, options);
    const articulation::NormalHistogram h = articulation::BuildNormalHistogram(normals, f.mask);
    const std::vector<articulation::Part> parts =
        articulation::SegmentParts(normals, f.mask, h, articulation::ClusterOptions{});
    planes = 0;
    for (const articulation::Part& p : parts) {
      const std::optional<articulation::Plane> plane = articulation::FitPlane(f.cloud, p.points);
      planes += plane ? 1 : 0;
      benchmark::DoNotOptimize(plane);
    }
  }
  Describe(state, f);
  state.counters["points"] = f.tool_points;
  state.counters["planes"] = static_cast<double>(planes);
}
void BM_PerFrame(benchmark::State& state) { PerFrame(state, articulation::NormalOptions{}); }

// In the order of the pipeline.
void RegisterAll() {
  using articulation::NormalMethod;
  benchmark::RegisterBenchmark("BM_ToolMask", BM_ToolMask)->Unit(benchmark::kMillisecond);
  for (NormalMethod m :
       {NormalMethod::kIntegralAverage3dGradient, NormalMethod::kIntegralCovariance,
        NormalMethod::kIntegralAverageDepthChange, NormalMethod::kKdTree}) {
    benchmark::RegisterBenchmark(("BM_Normals/" + articulation::NormalMethodName(m)).c_str(),
                                 [m](benchmark::State& state) { Normals(state, m, false, true); })
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::RegisterBenchmark("BM_Normals/integral-covariance/whole_frame_toolmask",
                               [](benchmark::State& state) {
                                 Normals(state, NormalMethod::kIntegralCovariance, false, false);
                               })
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_Normals/integral-covariance/whole_frame",
                               [](benchmark::State& state) {
                                 Normals(state, NormalMethod::kIntegralCovariance, true, false);
                               })
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_Normals/kdtree/whole_frame", [](benchmark::State& state) {
    Normals(state, NormalMethod::kKdTree, true, false);
  })->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_HistogramAndSegmentation", BM_HistogramAndSegmentation)
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_Planes", BM_Planes)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_PerFrame", BM_PerFrame)->Unit(benchmark::kMillisecond);
  // The same with the previous default (docs/flap-normals.md).
  benchmark::RegisterBenchmark("BM_PerFrame/integral-covariance", [](benchmark::State& state) {
    articulation::NormalOptions o;
    o.method = NormalMethod::kIntegralCovariance;
    PerFrame(state, o);
  })->Unit(benchmark::kMillisecond);
  // The whole per-frame perception as `toolframe flap` runs it: the depth PNG decoded and
  // back-projected, the tool mask, normals, histogram, parts (their largest regions), planes.
  benchmark::RegisterBenchmark("BM_PerceiveFrame", [](benchmark::State& state) {
    const Fixture& f = Get();
    articulation::FlapOptions o;
    o.crop.self_boxes = {{Eigen::Vector3d(-0.05, -0.05, -0.2), Eigen::Vector3d(0.05, 0.05, 0.095)}};
    std::size_t parts = 0;
    for (auto _ : state) {
      const articulation::Perception p =
          articulation::PerceiveFrame(f.data, f.data.frame(f.frame_index), o);
      parts = p.parts.size();
      benchmark::DoNotOptimize(p);
    }
    state.counters["parts"] = static_cast<double>(parts);
  })->Unit(benchmark::kMillisecond);
}

}  // namespace

int main(int argc, char** argv) {
  RegisterAll();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
