#!/usr/bin/env python3
"""toolframe's Chan-Vese level set against scikit-image's chan_vese, on the same images and the same
initial contours, in one run (docs/levelset.md).

  toolframe stereo-tip --dataset D --out O --debug-dir DBG        # writes each frame's window
  scripts/compare_levelset.py --dataset D --debug DBG --bin build/release/tests/bench/toolframe_levelset_compare

For every frame with <id>_grey.png, <id>_initial.png and <id>_roi.txt in DBG: toolframe's level set
(paper 1's mu = 10 on grey levels 0..255, lambdas 1) and skimage's (the same energy: skimage scales
the image to [0, 1], so mu becomes 10 / range^2; lambdas 1, dt 0.5, tol 1e-3, at most 500
iterations) from the same initial contour; the IoU of each result with the tool's mask from the
rendered labels (tool body and tip part) in the window; the time of each call alone. Prints the
medians and the speed ratio; --json FILE writes the per-frame figures.
"""
import argparse
import glob
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from PIL import Image
from scipy import ndimage
from skimage.segmentation import chan_vese


def energy(g01, mask, mu):
    """Eq. A.1 for a sharp partition, in skimage's units (image scaled to [0, 1]): mu * length +
    sum of squared deviations from each side's mean. Length: the count of 4-neighbour label changes."""
    e = 0.0
    for m in (mask, ~mask):
        if m.any():
            e += float(((g01[m] - g01[m].mean()) ** 2).sum())
    length = float((mask[1:, :] != mask[:-1, :]).sum() + (mask[:, 1:] != mask[:, :-1]).sum())
    return mu * length + e


def iou(a, b):
    u = np.logical_or(a, b).sum()
    return 1.0 if u == 0 else float(np.logical_and(a, b).sum()) / u


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--dataset", required=True)
    p.add_argument("--debug", required=True)
    p.add_argument("--bin", required=True, help="toolframe_levelset_compare")
    p.add_argument("--max", type=int, default=0, help="at most this many frames (0: all)")
    p.add_argument("--json", default="")
    p.add_argument("--tol", type=float, default=1e-3, help="skimage's tolerance (0: run all iterations)")
    p.add_argument("--iterations", type=int, default=500, help="skimage's max_num_iter")
    a = p.parse_args()
    ids = sorted(os.path.basename(f)[: -len("_initial.png")] for f in glob.glob(os.path.join(a.debug, "*_initial.png")))
    if a.max:
        ids = ids[: a.max]
    if not ids:
        print(f"error: {a.debug}: no <id>_initial.png (run toolframe stereo-tip --debug-dir first)", file=sys.stderr)
        return 2
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in ids:
            grey = np.array(Image.open(os.path.join(a.debug, f"{i}_grey.png")).convert("L"))
            init = np.array(Image.open(os.path.join(a.debug, f"{i}_initial.png")).convert("L")) > 0
            x, y, w, h = (int(v) for v in open(os.path.join(a.debug, f"{i}_roi.txt")).read().split())
            labels = np.array(Image.open(os.path.join(a.dataset, "truth", "labels", f"{i}_left.png")))
            truth = np.isin(labels[y : y + h, x : x + w], (1, 2))
            if init.all() or not init.any():
                continue
            out = os.path.join(tmp, f"{i}.png")
            r = subprocess.run([a.bin, os.path.join(a.debug, f"{i}_grey.png"), os.path.join(a.debug, f"{i}_initial.png"), out],
                               capture_output=True, text=True)
            if r.returncode != 0:
                print(f"error: {a.bin}: {r.stderr.strip()}", file=sys.stderr)
                return 1
            ours_ms = float(r.stdout.split()[3])
            ours = np.array(Image.open(out)) > 0
            g = grey.astype(float)
            span = max(1.0, g.max() - g.min())
            phi0 = ndimage.distance_transform_edt(init) - ndimage.distance_transform_edt(~init)
            t0 = time.perf_counter()
            sk = chan_vese(g, mu=10.0 / span ** 2, lambda1=1, lambda2=1, tol=a.tol, max_num_iter=a.iterations, dt=0.5,
                           init_level_set=phi0)
            sk_ms = 1000 * (time.perf_counter() - t0)
            g01 = (g - g.min()) / span
            mu = 10.0 / span ** 2
            rows.append({"energy_initial": energy(g01, init, mu), "energy_toolframe": energy(g01, ours, mu),
                         "energy_skimage": energy(g01, sk, mu)})
            rows[-1].update({"frame": i, "pixels": int(g.size), "iou_initial": iou(init, truth), "iou_toolframe": iou(ours, truth),
                         "iou_skimage": iou(sk, truth), "iou_between": iou(ours, sk), "ms_toolframe": ours_ms, "ms_skimage": sk_ms})
    med = lambda k: float(np.median([r[k] for r in rows]))
    print(f"{len(rows)} frames (windows of median {med('pixels'):.0f} px)")
    for k in ("iou_initial", "iou_toolframe", "iou_skimage", "iou_between", "energy_initial",
              "energy_toolframe", "energy_skimage"):
        print(f"  median {k}: {med(k):.3f}")
    lower = sum(r["energy_toolframe"] < r["energy_skimage"] for r in rows)
    print(f"  toolframe ends at the lower energy in {lower} of {len(rows)} windows")
    print(f"  median time: toolframe {med('ms_toolframe'):.1f} ms, skimage {med('ms_skimage'):.1f} ms, "
          f"ratio {med('ms_skimage') / med('ms_toolframe'):.1f}x (per-frame ratio median "
          f"{float(np.median([r['ms_skimage'] / r['ms_toolframe'] for r in rows])):.1f}x)")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
