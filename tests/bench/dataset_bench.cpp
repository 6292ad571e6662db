// How long opening and checking a dataset takes: manifest parsing by frame count, full validation
// of the default dataset, PCD decoding, rotation conversions. Run: scripts/bench.sh
#include <benchmark/benchmark.h>

#include <nlohmann/json.hpp>
#include <random>

#include "toolframe/core/json.h"
#include "toolframe/core/rotation.h"
#include "toolframe/dataset/cloud.h"
#include "toolframe/dataset/manifest.h"
#include "toolframe/dataset/validate.h"

namespace {
using nlohmann::json;

std::string SyntheticManifest(int frames) {
  std::mt19937 rng(42);
  std::normal_distribution<double> n(0.0, 1.0);
  json j = {{"format", "toolframe.dataset/1"},
            {"name", "bench"},
            {"sensors", {{"stereo", {{"type", "stereo"}, {"calibration", "calib/stereo.yaml"}}}}}};
  json list = json::array();
  for (int i = 0; i < frames; ++i) {
    const Eigen::Quaterniond q = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
    const Eigen::Matrix3d r = q.toRotationMatrix();
    json m = json::array();
    for (int row = 0; row < 3; ++row) {
      for (int c = 0; c < 3; ++c) m.push_back(r(row, c));
      m.push_back(n(rng));
    }
    for (double v : {0.0, 0.0, 0.0, 1.0}) m.push_back(v);
    list.push_back({{"id", std::to_string(i)},
                    {"timestamp_ns", i * 33'000'000LL},
                    {"sensor", "stereo"},
                    {"grasp", "g" + std::to_string(i / 10)},
                    {"files",
                     {{"left", "left/" + std::to_string(i) + ".png"},
                      {"right", "right/" + std::to_string(i) + ".png"}}},
                    {"camera_from_hand", m},
                    {"target_in_camera", {0.0, 0.0, 0.8}}});
  }
  j["frames"] = list;
  return j.dump();
}

void BM_ParseManifest(benchmark::State& state) {
  const std::string text = SyntheticManifest(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    const json document = toolframe::ParseJsonStrict(text, "dataset.json");
    benchmark::DoNotOptimize(toolframe::dataset::ParseManifest(document, "dataset.json"));
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(text.size()));
}
BENCHMARK(BM_ParseManifest)->Arg(170)->Arg(10000)->Unit(benchmark::kMillisecond);

void BM_ValidateDefaultDataset(benchmark::State& state) {
  toolframe::dataset::ValidateOptions options;
  options.progress = false;
  options.threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    const auto report =
        toolframe::dataset::ValidateDataset(TOOLFRAME_SOURCE_DIR "/datasets/default", options);
    if (!report.ok()) state.SkipWithError("default dataset invalid");
  }
}
BENCHMARK(BM_ValidateDefaultDataset)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_ReadPcd640x480(benchmark::State& state) {
  for (auto _ : state) {
    benchmark::DoNotOptimize(toolframe::dataset::ReadPcd(
        TOOLFRAME_SOURCE_DIR
        "/datasets/third_party/contract-samples/rgbd-table-mug/clouds/0000.pcd"));
  }
}
BENCHMARK(BM_ReadPcd640x480)->Unit(benchmark::kMillisecond);

void BM_EulerRoundTrip(benchmark::State& state) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<Eigen::Matrix3d> rotations;
  for (int i = 0; i < 1024; ++i) {
    rotations.push_back(
        Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix());
  }
  std::size_t i = 0;
  for (auto _ : state) {
    const Eigen::Vector3d angles = toolframe::EulerFromMatrix(
        toolframe::EulerConvention::kIntrinsicZYX, rotations[i++ & 1023]);
    benchmark::DoNotOptimize(
        toolframe::MatrixFromEuler(toolframe::EulerConvention::kIntrinsicZYX, angles));
  }
}
BENCHMARK(BM_EulerRoundTrip);

}  // namespace

BENCHMARK_MAIN();
