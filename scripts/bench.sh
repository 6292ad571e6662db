#!/usr/bin/env bash
# Runs the benchmarks (release build) and prints medians of 5 repetitions. By hand, not in CI.
# Usage: scripts/bench.sh [--benchmark_filter=REGEX]
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --preset release >/dev/null
benches=(toolframe_dataset_bench toolframe_pivot_bench toolframe_formats_bench toolframe_render_bench toolframe_synth_bench
         toolframe_stereo_tip_bench toolframe_motion_tip_bench toolframe_tip_estimation_bench)
cmake --build --preset release -j "$(nproc)" --target "${benches[@]}"
for bench in "${benches[@]}"; do
  echo "== $bench"
  "build/release/tests/bench/$bench" --benchmark_repetitions=5 \
    --benchmark_report_aggregates_only=true "$@" 2>&1 | grep -E "median|^Run|^CPU|Benchmark"
done
