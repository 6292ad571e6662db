// How long the maximum-likelihood tip takes (paper 2, eqs. 1-2): 100 detections of the synthetic
// wrist sweep of tests/tip_estimation/scene.h (2 px noise, 20 % false detections, seed 3), solved
// with sigma_t, sigma_f and m fixed (Ceres Levenberg-Marquardt, the default; Ceres L-BFGS;
// Nelder-Mead) and with sigma_t and m by EM. The same data for every entry. Run: scripts/bench.sh
#include <benchmark/benchmark.h>

#include "tip_estimation/scene.h"
#include "toolframe/tip_estimation/estimator.h"

namespace {

using toolframe::tip_estimation::EstimateOptions;
using toolframe::tip_estimation::EstimateTip;
using toolframe::tip_estimation::Solver;

const toolframe::tip_estimation::testing::Scene& Data() {
  static const auto scene = [] {
    toolframe::tip_estimation::testing::SceneSpec spec;
    spec.views = 100;
    spec.noise_px = 2.0;
    spec.outlier_fraction = 0.2;
    spec.seed = 3;
    return toolframe::tip_estimation::testing::MakeScene(spec);
  }();
  return scene;
}

EstimateOptions Fixed(Solver solver) {
  EstimateOptions options;
  options.sigma_t_px = 2.0;
  options.sigma_f_px = 400.0;
  options.mixing = 0.2;
  options.solver = solver;
  return options;
}

void Run(benchmark::State& state, const EstimateOptions& options) {
  const auto& scene = Data();
  int iterations = 0, em = 0;
  bool usable = true;
  for (auto _ : state) {
    const auto e = EstimateTip(scene.camera, scene.observations, options);
    benchmark::DoNotOptimize(e.tip_in_hand_m);
    iterations = e.solver_iterations;
    em = e.em_iterations;
    usable = usable && e.usable;
  }
  state.counters["solver_iterations"] = iterations;
  state.counters["em_iterations"] = em;
  if (!usable) state.SkipWithError("estimate not usable");
}

void BM_TipFixedCeres(benchmark::State& state) { Run(state, Fixed(Solver::kCeres)); }
void BM_TipFixedCeresLbfgs(benchmark::State& state) { Run(state, Fixed(Solver::kCeresLbfgs)); }
void BM_TipFixedNelderMead(benchmark::State& state) { Run(state, Fixed(Solver::kNelderMead)); }
void BM_TipEmCeres(benchmark::State& state) { Run(state, EstimateOptions{}); }
void BM_TipEmNelderMead(benchmark::State& state) {
  EstimateOptions options;
  options.solver = Solver::kNelderMead;
  Run(state, options);
}

}  // namespace

BENCHMARK(BM_TipFixedCeres)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TipFixedCeresLbfgs)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TipFixedNelderMead)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TipEmCeres)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TipEmNelderMead)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
