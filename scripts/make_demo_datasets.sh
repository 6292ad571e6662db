#!/usr/bin/env bash
# Regenerates the embedded demo datasets datasets/{stereo-drill-demo,motion-drill-demo,flap-demo}
# with `toolframe synth demos` (their options are defined once, in lib/toolframe/synth/demos.cpp).
# The same binary on the same platform gives byte-identical files.
#   scripts/make_demo_datasets.sh           rewrite them (each replaced only once fully written)
#   scripts/make_demo_datasets.sh --check   regenerate into a temporary folder and compare bytes
# The binary: $TOOLFRAME, else the newer of build/release and build/ci (build it first:
# scripts/demo.sh or cmake --build --preset ci).
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/toolframe_bin.sh
source scripts/toolframe_bin.sh
names=(stereo-drill-demo motion-drill-demo flap-demo)
work=$(mktemp -d datasets/.demos-XXXXXX)
trap 'rm -rf "$work"' EXIT
"$bin" synth demos --out "$work"
if [[ "${1:-}" == "--check" ]]; then
  status=0
  for name in "${names[@]}"; do
    if diff -r -q "$work/$name" "datasets/$name"; then
      echo "identical: datasets/$name"
    else
      echo "differs: datasets/$name" >&2
      status=1
    fi
  done
  exit $status
fi
for name in "${names[@]}"; do
  rm -rf "datasets/$name.old"
  if [[ -e "datasets/$name" ]]; then mv "datasets/$name" "datasets/$name.old"; fi
  mv "$work/$name" "datasets/$name"
  rm -rf "datasets/$name.old"
  echo "wrote datasets/$name ($(du -sh "datasets/$name" | cut -f1))"
done
