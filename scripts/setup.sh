#!/usr/bin/env bash
# Installs every system dependency of toolframe through apt: one list, idempotent.
# Run as root on Debian 12 (bookworm). As another user it prints the exact command to run instead.
set -euo pipefail

# The one list. Grouped by what needs it; keep it sorted inside each group.
PACKAGES=(
  # build
  build-essential ccache clang clang-format clang-tidy cmake git libclang-rt-14-dev ninja-build pkg-config
  # core, cli
  libcli11-dev libeigen3-dev nlohmann-json3-dev
  # controller formats (export/import): XML (URDF, Staubli) and YAML (ROS 2)
  libtinyxml2-dev libyaml-cpp-dev
  # camera, dataset, detectors
  libassimp-dev libceres-dev libopencv-dev libpcl-dev
  # rendering (offscreen OpenGL through Mesa) and simulation
  libegl-dev libgl-dev libgles-dev libosmesa6-dev libmujoco-dev
  # control adapters (URDF kinematics)
  libkdl-parser-dev liborocos-kdl-dev liburdfdom-dev libtinyxml-dev
  # tests and benchmarks
  libbenchmark-dev libgmock-dev libgtest-dev
  # scripts: plots, schema checks
  python3 python3-jsonschema python3-matplotlib python3-numpy python3-skimage
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages are installed"
  exit 0
fi

cmd="apt-get install -y --no-install-recommends ${missing[*]}"
if [ "$(id -u)" -ne 0 ]; then
  echo "setup: ${#missing[@]} packages are missing; run as root:"
  echo "  apt-get update && $cmd"
  exit 1
fi

echo "setup: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
# shellcheck disable=SC2086
apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "setup: done"
