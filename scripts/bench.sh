#!/usr/bin/env bash
# Runs the benchmarks (release build) and prints medians of 5 repetitions. By hand, not in CI.
# Usage: scripts/bench.sh [--benchmark_filter=REGEX]
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --preset release >/dev/null
benches=(toolframe_dataset_bench toolframe_pivot_bench toolframe_formats_bench toolframe_render_bench toolframe_synth_bench
         toolframe_stereo_tip_bench toolframe_motion_tip_bench toolframe_tip_estimation_bench
         toolframe_articulation_bench)
cmake --build --preset release -j "$(nproc)" --target "${benches[@]}"
for bench in "${benches[@]}"; do
  echo "== $bench"
  out=$("build/release/tests/bench/$bench" --benchmark_repetitions=5 \
    --benchmark_report_aggregates_only=true "$@" 2>&1)
  grep -E "median|^Run|^CPU|Benchmark" <<<"$out"
  if [[ $bench == toolframe_articulation_bench ]]; then
    # PCL's k-d tree NormalEstimation against the integral-image normals on the same cloud, from
    # the medians of this one run (CPU time: single-threaded, and steadier on a shared machine).
    awk '$1 ~ /_median$/ { t = $4; if ($5 == "us") t /= 1000; else if ($5 == "s") t *= 1000;
                           else if ($5 == "ns") t /= 1e6; ms[substr($1, 1, length($1) - 7)] = t }
         function ratio(a, b, what) {
           if ((a in ms) && (b in ms) && ms[b] > 0)
             printf "ratio %s / %s (%s, CPU time): %.1fx (%.3f ms / %.3f ms)\n", a, b, what, ms[a] / ms[b], ms[a], ms[b] }
         END {
           ratio("BM_Normals/kdtree", "BM_Normals/integral-covariance", "the tool points")
           ratio("BM_Normals/kdtree", "BM_Normals/integral-3d-gradient", "the tool points")
           ratio("BM_Normals/kdtree", "BM_Normals/integral-depth-change", "the tool points")
           ratio("BM_Normals/kdtree/whole_frame", "BM_Normals/integral-covariance/whole_frame", "every valid point")
         }' <<<"$out"
  fi
done
