#!/usr/bin/env bash
# Paper 3's normal-histogram segmentation (`toolframe flap`) on the real PCL test clouds, as the
# figures docs/figures/flap-real-<name>.png of docs/flap-real-clouds.md. By hand only (not run by CI
# or at run time): it reads the clouds from ../shared/data/pointclouds (or $POINTCLOUDS), wraps each
# in a one-frame rgbd dataset under a temporary folder (identity camera_from_hand, a 20 m region of
# interest), validates it, runs `toolframe flap --max-parts 4 --overlays`, and plots the overlay, the
# normal histogram and a plane per part with scripts/plot_real_cloud_parts.py. Each part's table
# (markdown) is printed.
#   scripts/make_real_cloud_figures.sh            write the figures
#   KEEP=1 scripts/make_real_cloud_figures.sh     also keep the datasets and flap outputs (path printed)
# The binary: $TOOLFRAME, else the newer of build/release and build/ci (cmake --build --preset ci).
# Python: $PYTHON, else /usr/bin/python3 (numpy, matplotlib, PIL; scipy for the regions).
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/toolframe_bin.sh
source scripts/toolframe_bin.sh
py=${PYTHON:-/usr/bin/python3}
clouds=${POINTCLOUDS:-../shared/data/pointclouds}
if [[ ! -d "$clouds" ]]; then
  echo "error: no point-cloud folder $clouds (set POINTCLOUDS)" >&2
  exit 2
fi
work=$(mktemp -d /tmp/flap-real-XXXXXX)
if [[ -n "${KEEP:-}" ]]; then echo "keeping $work"; else trap 'rm -rf "$work"' EXIT; fi

# name | PCD | extra flap options (the defaults unless they clearly fail; docs/flap-real-clouds.md)
runs=(
  "table-mug|table_scene_mug_stereo_textured.pcd|"
  "milk-clorox|milk_cartoon_all_small_clorox.pcd|"
  "office-defaults|office1.pcd|"
  "office|office1.pcd|--max-depth-jump-m 0.1 --normal-smoothing-px 40"
)

for run in "${runs[@]}"; do
  IFS='|' read -r name pcd extra <<<"$run"
  src="$clouds/$pcd"
  [[ -f "$src" ]] || { echo "error: no cloud $src" >&2; exit 2; }
  # The intrinsics must have the cloud's size: 640x480 gets the usual Kinect/PrimeSense values
  # (fx = fy = 525), another size a focal length scaled to the width.
  width=$(grep -a -m1 '^WIDTH ' "$src" | awk '{print $2}')
  height=$(grep -a -m1 '^HEIGHT ' "$src" | awk '{print $2}')
  if [[ -z "$width" || -z "$height" || "$height" -lt 2 ]]; then
    echo "error: $src is not an organized cloud (WIDTH '$width', HEIGHT '$height')" >&2
    exit 2
  fi
  ds="$work/$name/dataset"
  mkdir -p "$ds/clouds"
  cp "$src" "$ds/clouds/0000.pcd"
  "$py" - "$ds" "$pcd" "$width" "$height" <<'EOF'
import json, sys
ds, pcd, w, h = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
f = 525.0 * w / 640.0
manifest = {
    "format": "toolframe.dataset/1",
    "name": "real-" + pcd.rsplit(".", 1)[0],
    "description": f"One real organized {w}x{h} PCL test cloud ({pcd}, PCL test data, BSD-3, "
                   "../shared/data/SOURCES.md); identity hand pose (no robot, no flap motion).",
    "sensors": {"rgbd": {"type": "rgbd",
                         "intrinsics": {"width": w, "height": h, "fx": f, "fy": f,
                                        "cx": (w - 1) / 2.0, "cy": (h - 1) / 2.0},
                         "depth_scale_m": 0.001}},
    "frames": [{"id": "0000", "timestamp_ns": 0, "sensor": "rgbd", "files": {"cloud": "clouds/0000.pcd"},
                "camera_from_hand": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]}],
}
json.dump(manifest, open(ds + "/dataset.json", "w"), indent=2)
EOF
  "$bin" dataset validate "$ds"
  out="$work/$name/flap"
  # One frame, no contact point, no motion: the grasp is "not usable" (exit 1); the per-frame
  # records and overlays are what is wanted here.
  read -r -a extra_args <<<"$extra"
  set +e
  "$bin" flap --dataset "$ds" --out "$out" --overlays "$out/overlays" --max-parts 4 \
    --roi-min=-10,-10,-10 --roi-max=10,10,10 "${extra_args[@]}" >"$work/$name/flap.log" 2>&1
  rc=$?
  set -e
  if [[ $rc -gt 1 || ! -s "$out/flap.jsonl" || ! -f "$out/overlays/0000.png" ]]; then
    echo "error: toolframe flap failed on $name (exit $rc):" >&2
    cat "$work/$name/flap.log" >&2
    exit 1
  fi
  echo "== $name ($pcd; flap --max-parts 4${extra:+ $extra})"
  "$py" scripts/plot_real_cloud_parts.py --cloud "$ds/clouds/0000.pcd" --overlay "$out/overlays/0000.png" \
    --records "$out/flap.jsonl" --out "docs/figures/flap-real-$name.png" \
    --title "$pcd: toolframe flap --max-parts 4${extra:+ $extra}"
done
