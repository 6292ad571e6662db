#!/bin/bash
# Issue 6's evaluation, run by hand (not in CI): synthetic motion-tip sequences of the eight tools
# with seeds SEED+1..SEED+8, the detector, the 3D estimate, and the estimate again with 30 % of the
# detections replaced by random false ones. Prints one line per tool and the totals.
#   scripts/eval_motion_tip.sh [SEED] [OUT] [SEQUENCES_PER_TOOL]   (defaults 7000 /tmp/motion-eval 2)
# MOTION_TIP_ARGS (environment): extra detector options for `toolframe motion-tip`, e.g.
# MOTION_TIP_ARGS="--canny-low 30 --canny-high 80". Sequences already in OUT are reused.
# TOOLS (environment): the tools, in order (seeds SEED+1.. follow it); default the eight
# development tools. The held-out ones: TOOLS="nut-screwdriver flat-brush".
set -euo pipefail
seed=${1:-7000}; out=${2:-/tmp/motion-eval}; count=${3:-2}
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${TOOLFRAME_BIN:-$here/build/release/apps/toolframe/toolframe}
py=/usr/bin/python3
if [ ! -x "$bin" ]; then
  echo "error: $bin not found: build it (cmake --preset release && cmake --build --preset release)" \
       "or set TOOLFRAME_BIN" >&2
  exit 2
fi
mkdir -p "$out"
i=0
tools=${TOOLS:-drill pencil flat-screwdriver screwdriver file allen-key machinist-hammer rubber-mallet}
for tool in $tools; do
  i=$((i + 1)); d=$out/data-$tool; o=$out/run-$tool
  [ -f "$d/dataset.json" ] || "$bin" synth motion-tip --out "$d" --count "$count" --seed $((seed + i)) \
      --tool "$tool" --image-format jpg > /dev/null
  rm -rf "$o"; mkdir -p "$o"
  # shellcheck disable=SC2086
  "$bin" motion-tip --dataset "$d" --out "$o" --threads 1 --track ${MOTION_TIP_ARGS:-} --json \
      > "$o/summary.json" || true
  "$bin" eval motion-tip --dataset "$d" --detections "$o/detections.jsonl" --tool "$o/tool.json" \
      --tracks "$o/tracks.jsonl" --json > "$o/eval.json"
  $py "$here/scripts/corrupt_detections.py" "$o/detections.jsonl" "$o/corrupt.jsonl" --share 0.3 \
      --seed $((seed + i))
  mkdir -p "$o/corrupt"
  "$bin" motion-tip --dataset "$d" --out "$o/corrupt" --detections "$o/corrupt.jsonl" > /dev/null || true
  "$bin" eval motion-tip --dataset "$d" --detections "$o/corrupt.jsonl" --tool "$o/corrupt/tool.json" \
      --json > "$o/eval-corrupt.json"
done
$py - "$out" <<'PY'
import json, sys, glob, os, statistics
out = sys.argv[1]
hits = vis = thits = tvis = prim = 0; errs = []; cerrs = []; refused = crefused = 0; ms = []
print("%-17s %6s %7s %8s %s | %s" % ("tool", "2D hit", "tracked", "ms/frame", "3D error per grasp (mm)", "with 30 % false"))
for d in sorted(glob.glob(out + "/run-*")):
    tool = d.split("run-")[1]
    e = json.load(open(d + "/eval.json")); c = json.load(open(d + "/eval-corrupt.json"))
    s = json.load(open(d + "/summary.json"))
    r = e["robot"]; hits += r["hits"]; vis += r["visible_frames"]; prim += r.get("hits_primary_tip", r["hits"]); ms.append(s["median_ms"]["total"])
    tr = e.get("tracks", {"hits": 0, "visible_frames": 0}); thits += tr["hits"]; tvis += tr["visible_frames"]
    g = ["%.1f" % x["tip_error_mm"] if x["usable"] else "refused" for x in e["grasps"]]
    gc = ["%.1f" % x["tip_error_mm"] if x["usable"] else "refused" for x in c["grasps"]]
    errs += [x["tip_error_mm"] for x in e["grasps"] if x["usable"]]; refused += sum(not x["usable"] for x in e["grasps"])
    cerrs += [x["tip_error_mm"] for x in c["grasps"] if x["usable"]]; crefused += sum(not x["usable"] for x in c["grasps"])
    trate = "%5.1f%%" % (100.0 * tr["hits"] / tr["visible_frames"]) if tr["visible_frames"] else "     -"
    print("%-17s %5.1f%% %7s %8.1f %s | %s" % (tool, 100.0 * r["hit_rate"], trate, s["median_ms"]["total"], " ".join(g), " ".join(gc)))
n = len(errs)
print("2D: %d of %d visible-tip robot frames within max(5 px, tip radius): %.1f %%" % (hits, vis, 100.0 * hits / max(1, vis)))
print("2D on each tool's first tip only (a hammer's face, not its peen or second face): %d: %.1f %%" % (prim, 100.0 * prim / max(1, vis)))
print("tracked (usable grasps only): %d of %d visible-tip frames within the tolerance: %.1f %%" % (thits, tvis, 100.0 * thits / max(1, tvis)))
print("3D: %d usable grasps, %d refused; within 5 mm: %d; median %.1f mm" % (n, refused, sum(x <= 5 for x in errs), statistics.median(errs) if errs else float("nan")))
print("3D with 30 %% false: %d usable, %d refused; within 5 mm: %d; median %.1f mm" % (len(cerrs), crefused, sum(x <= 5 for x in cerrs), statistics.median(cerrs) if cerrs else float("nan")))
print("detector median of the tools' median ms/frame (one thread): %.1f" % statistics.median(ms))
PY
