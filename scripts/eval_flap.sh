#!/usr/bin/env bash
# Issue 7's figures for the flap tracker (docs/flap.md): synth flap-depth sweeps of varied wipers
# (flap and handle sizes, sweep range and length, grasp, camera, clutter all drawn per seed) on
# seeds not used in development (development used 901-906), then toolframe flap and eval flap.
#   scripts/eval_flap.sh [SEED_BASE=7100] [OUT=/tmp/flap-eval] [SEEDS=10]
# Prints one line per seed and writes OUT/summary.json (every seed's eval.json merged).
set -euo pipefail
cd "$(dirname "$0")/.."
base=${1:-7100}
out=${2:-/tmp/flap-eval}
seeds=${3:-10}
bin=${TOOLFRAME_BIN:-build/ci/apps/toolframe/toolframe}
if [[ ! -x "$bin" ]]; then
  echo "error: $bin: no toolframe binary (build it, or set TOOLFRAME_BIN)" >&2
  exit 2
fi
mkdir -p "$out"
# The synthetic hand's self-filter box in the hand frame (lib/toolframe/synth/scene_parts.cpp Hand()).
self_box="-0.05,-0.05,-0.2,0.05,0.05,0.095"
for ((i = 1; i <= seeds; ++i)); do
  seed=$((base + i))
  # Per-seed geometry, reproducible from the seed (awk's srand).
  read -r flap_l flap_w handle_l end frames < <(awk -v s="$seed" 'BEGIN { srand(s);
    printf "%.3f %.3f %.3f %.0f %d\n", 0.06 + 0.06 * rand(), 0.04 + 0.04 * rand(), 0.10 + 0.06 * rand(),
      95 + 45 * rand(), 40 + int(41 * rand()) }')
  d="$out/data-$seed"
  o="$out/run-$seed"
  rm -rf "$d" "$o"
  "$bin" synth flap-depth --out "$d" --seed "$seed" --count 2 --frames "$frames" \
    --flap-length-m "$flap_l" --flap-width-m "$flap_w" --handle-length-m "$handle_l" \
    --angle-end-deg "$end" > /dev/null
  "$bin" flap --dataset "$d" --out "$o" --self-box="$self_box" ${FLAP_FLAGS:-} > /dev/null || true
  "$bin" eval flap --dataset "$d" --records "$o/flap.jsonl" --tool "$o/tool.json" --out "$o" > /dev/null
  echo "seed $seed: flap ${flap_l}x${flap_w} m, handle ${handle_l} m, 0-${end} deg, ${frames} frames"
done
/usr/bin/python3 - "$out" "$base" "$seeds" <<'PY'
import json, sys, math
out, base, n = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
g_all = []
for i in range(1, n + 1):
    e = json.load(open(f"{out}/run-{base + i}/eval.json"))
    for g in e["per_grasp"]:
        g["seed"] = base + i
        g_all.append(g)
def pct(v, q):
    v = sorted(v); return v[min(len(v) - 1, max(0, math.ceil(q * len(v)) - 1))] if v else float("nan")
turned = sum(g["frames_turned"] for g in g_all)
ax_ok = sum(round(g["axis_within_tolerance"] * g["frames_turned"]) for g in g_all)
pt_ok = sum(round(g["axis_point_within_tolerance"] * g["frames_turned"]) for g in g_all)
usable = [g for g in g_all if g.get("final_usable")]
th = [g["theta_rms_deg"] for g in g_all]
thc = [g["theta_causal_rms_deg"] for g in g_all]
conv = [g["axis_converged_turn_deg"] for g in g_all]
s = {
  "grasps": len(g_all), "usable": len(usable),
  "turned_frames": turned,
  "axis_within_1deg_fraction": ax_ok / max(1, turned),
  "point_within_5mm_fraction": pt_ok / max(1, turned),
  "axis_error_deg_max_per_grasp_median": pct([g["axis_error_deg"]["max"] for g in g_all], 0.5),
  "axis_converged_turn_deg_median": pct([c for c in conv if c is not None], 0.5),
  "axis_converged_turn_deg_max": max([c for c in conv if c is not None], default=float("nan")),
  "axis_never_converged": sum(c is None for c in conv),
  "l1_l2_error_mm_p95_max": max(g["l1_l2_error_mm"]["p95"] for g in g_all),
  "final_axis_error_deg_max": max((g["final_axis_error_deg"] for g in usable), default=float("nan")),
  "final_point_error_mm_max": max((g["final_axis_point_error_mm"] for g in usable), default=float("nan")),
  "theta_rms_deg_median": pct(th, 0.5), "theta_rms_deg_max": max(th),
  "theta_rms_over_2deg": sum(t > 2 for t in th),
  "theta_causal_rms_deg_median": pct(thc, 0.5), "theta_causal_rms_deg_max": max(thc),
}
json.dump({"summary": s, "grasps": g_all}, open(f"{out}/summary.json", "w"), indent=1)
for k, v in s.items(): print(f"{k}: {v:.3f}" if isinstance(v, float) else f"{k}: {v}")
for g in g_all:
    if g["axis_within_tolerance"] < 1 or g["theta_rms_deg"] > 2 or not g.get("final_usable"):
        print("  seed %d %s: axis in-tol %.2f (max %.2f deg), point in-tol %.2f, theta rms %.2f, final usable %s" % (
            g["seed"], g["grasp"], g["axis_within_tolerance"], g["axis_error_deg"]["max"],
            g["axis_point_within_tolerance"], g["theta_rms_deg"], g.get("final_usable")))
PY
