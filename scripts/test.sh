#!/usr/bin/env bash
# Builds toolframe and runs the whole test suite: the CI preset (RelWithDebInfo, warnings are errors),
# then the libFuzzer targets (clang) for a short bounded run. Installs missing packages first.
# Usage: scripts/test.sh            (from anywhere; as root on a fresh Debian 12 machine)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
jobs=$(nproc)

start=$(date +%s)
cmake --preset ci
cmake --build --preset ci -j "$jobs"
built=$(date +%s)
ctest --preset ci -j "$jobs" -LE fuzz
tested=$(date +%s)

cmake --preset fuzz
cmake --build --preset fuzz -j "$jobs"
ctest --preset fuzz
end=$(date +%s)
echo "test.sh: build $((built - start)) s, tests $((tested - built)) s, fuzz build + run $((end - tested)) s"
