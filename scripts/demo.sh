#!/usr/bin/env bash
# The main job on the embedded default dataset (datasets/default): installs missing packages, builds
# the toolframe binary, validates the dataset (every file decoded) and prints its summary.
# Later issues extend this to the detection pipeline.
# Usage: scripts/demo.sh [DATASET_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
dataset=${1:-datasets/default}
cmake --preset release
cmake --build --preset release -j "$(nproc)" --target toolframe
bin=build/release/apps/toolframe/toolframe
"$bin" dataset validate "$dataset"
"$bin" dataset info "$dataset"
