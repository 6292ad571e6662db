#!/usr/bin/env bash
# The main job on the embedded default dataset (datasets/default -> stereo-drill-demo): installs
# missing packages, builds the toolframe binary, validates the dataset (every file decoded), runs
# paper 1's stereo drill-bit detector on it and prints the fused tool transform of each grasp with
# its quality, evaluates it against the dataset's truth.json, writes the overlays; then a pivot
# (TCP) calibration of the sample recording, exported for a KUKA and a UR controller.
# Outputs go to build/demo/.
# Usage: scripts/demo.sh [DATASET_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
dataset=${1:-datasets/default}
cmake --preset release
cmake --build --preset release -j "$(nproc)" --target toolframe
bin=build/release/apps/toolframe/toolframe
out=build/demo
mkdir -p "$out"
"$bin" dataset validate "$dataset"
"$bin" dataset info "$dataset"
"$bin" stereo-tip --dataset "$dataset" --out "$out/stereo-tip" --overlays --threads "$(nproc)"
if [[ -f "$dataset/truth.json" ]]; then
  "$bin" eval stereo-tip --dataset "$dataset" --detections "$out/stereo-tip/detections.jsonl" \
    --tool "$out/stereo-tip/tool.json" --out "$out/stereo-tip"
fi
"$bin" pivot --poses datasets/samples/pivot/poses.csv --units mm --name probe --out "$out/pivot"
"$bin" export --tool "$out/pivot/tool.json" --format kuka --index 2 --out "$out/pivot/tool.dat"
"$bin" export --tool "$out/pivot/tool.json" --format ur --out "$out/pivot/tool.script"
cat "$out/pivot/tool.dat" "$out/pivot/tool.script"
echo "overlays: $out/stereo-tip/overlays/"
