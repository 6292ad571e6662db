#!/usr/bin/env python3
"""toolframe's Chan-Vese level set against scikit-image's chan_vese, on the same images and the same
initial contours, in one run (docs/levelset.md).

  toolframe synth stereo-tip --out D --count 20 --seed 100 --negatives 0
  toolframe stereo-tip --dataset D --out O --debug-dir DBG        # writes each frame's window
  taskset -c 0 scripts/compare_levelset.py --dataset D --debug DBG \\
      --bin build/lvl/tests/bench/toolframe_levelset_compare

Two image sets:
  windows  the detector's windows (<id>_grey.png, <id>_initial.png, <id>_roi.txt in DBG), the
           expanded depth region as the initial contour;
  crops    the left image (grey) around the tool (labels 1 and 2 of truth/labels/<id>_left.png,
           their bounding box plus --margin px), the tool's mask dilated by --dilate px (8) as the
           initial contour: a tool against its background, where the two-phase model fits.
The reference of the IoU is the tool's mask from the rendered labels (tool body and tip part).

Two protocols, both methods from the same contour on the same grey image:
  converged  each to its own convergence: toolframe's test (masks 6 iterations apart, at most 400
             iterations), skimage's tol 1e-3 (at most 500 iterations);
  fixed      exactly --iterations (200) iterations each (toolframe: no convergence test; skimage:
             tol 0).
The energy: paper 1's mu = 10 on grey levels 0..255, lambdas 1, for both (skimage scales the image
to [0, 1], so its mu is 10 / range^2; dt 0.5); reported as eq. A.1 of the final sharp partition in
skimage's units (mu * 4-neighbour length + squared deviations from each side's mean), the same
function for both. Times: the call alone (no IO, no process start), the median of --repeat calls.
Prints per set and protocol the medians of time, IoU and energy and the speed ratio; --json FILE
writes the per-image figures.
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


def tool_mask(dataset, frame):
    labels = np.array(Image.open(os.path.join(dataset, "truth", "labels", f"{frame}_left.png")))
    return np.isin(labels, (1, 2))


def windows(a):
    """The detector's windows: (name, grey uint8, initial bool, truth bool)."""
    ids = sorted(os.path.basename(f)[: -len("_initial.png")] for f in glob.glob(os.path.join(a.debug, "*_initial.png")))
    out = []
    for i in ids:
        grey = np.array(Image.open(os.path.join(a.debug, f"{i}_grey.png")).convert("L"))
        init = np.array(Image.open(os.path.join(a.debug, f"{i}_initial.png")).convert("L")) > 0
        x, y, w, h = (int(v) for v in open(os.path.join(a.debug, f"{i}_roi.txt")).read().split())
        truth = tool_mask(a.dataset, i)[y : y + h, x : x + w]
        if init.all() or not init.any():
            continue
        out.append((i, grey, init, truth))
    return out[: a.max] if a.max else out


def crops(a):
    """The left images around the tool, the tool's mask dilated by a.dilate px as the start."""
    out = []
    r = a.dilate
    yy, xx = np.mgrid[-r : r + 1, -r : r + 1]
    disk = xx * xx + yy * yy <= r * r
    for f in sorted(glob.glob(os.path.join(a.dataset, "left", "*.png"))):
        i = os.path.basename(f)[: -len(".png")]
        tool = tool_mask(a.dataset, i)
        if tool.sum() < 200:
            continue
        ys, xs = np.nonzero(tool)
        y0, y1 = max(0, ys.min() - a.margin), min(tool.shape[0], ys.max() + 1 + a.margin)
        x0, x1 = max(0, xs.min() - a.margin), min(tool.shape[1], xs.max() + 1 + a.margin)
        grey = np.array(Image.open(f).convert("L"))[y0:y1, x0:x1]
        truth = tool[y0:y1, x0:x1]
        init = ndimage.binary_dilation(truth, structure=disk)
        if init.all():
            continue
        out.append((i, grey, init, truth))
    return out[: a.max] if a.max else out


def run_toolframe(a, grey_png, init_png, out_png, extra):
    r = subprocess.run([a.bin, grey_png, init_png, out_png, "--repeat", str(a.repeat)] + extra,
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{a.bin}: {r.stderr.strip()}")
    f = r.stdout.split()
    return np.array(Image.open(out_png)) > 0, float(f[3]), int(f[1]), f[5] == "1"


def run_skimage(a, g, phi0, mu, tol, iterations):
    times = []
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        sk = chan_vese(g, mu=mu, lambda1=1, lambda2=1, tol=tol, max_num_iter=iterations, dt=0.5, init_level_set=phi0)
        times.append(1000 * (time.perf_counter() - t0))
    return sk, float(np.median(times))


def compare(a, name, items, tmp):
    rows = []
    for i, grey, init, truth in items:
        grey_png, init_png, out_png = (os.path.join(tmp, f"{name}_{i}_{k}.png") for k in ("grey", "initial", "out"))
        Image.fromarray(grey).save(grey_png)
        Image.fromarray(init.astype(np.uint8) * 255).save(init_png)
        g = grey.astype(float)
        span = max(1.0, g.max() - g.min())
        g01 = (g - g.min()) / span
        mu = 10.0 / span ** 2
        phi0 = ndimage.distance_transform_edt(init) - ndimage.distance_transform_edt(~init)
        row = {"set": name, "frame": i, "pixels": int(g.size), "iou_initial": iou(init, truth),
               "energy_initial": energy(g01, init, mu)}
        for protocol, extra, tol, its in (("converged", [], a.tol, 500),
                                          ("fixed", ["--iterations", str(a.iterations)], 0.0, a.iterations)):
            ours, ms, n, conv = run_toolframe(a, grey_png, init_png, out_png, extra)
            sk, sk_ms = run_skimage(a, g, phi0, mu, tol, its)
            row.update({f"{protocol}_ms_toolframe": ms, f"{protocol}_ms_skimage": sk_ms,
                        f"{protocol}_iterations_toolframe": n, f"{protocol}_converged_toolframe": conv,
                        f"{protocol}_iou_toolframe": iou(ours, truth), f"{protocol}_iou_skimage": iou(sk, truth),
                        f"{protocol}_energy_toolframe": energy(g01, ours, mu),
                        f"{protocol}_energy_skimage": energy(g01, sk, mu)})
        rows.append(row)
        print(f"  {name} {i}: " + ", ".join(f"{p} {row[p + '_ms_toolframe']:.1f}/{row[p + '_ms_skimage']:.1f} ms "
                                             f"IoU {row[p + '_iou_toolframe']:.2f}/{row[p + '_iou_skimage']:.2f}"
                                             for p in ("converged", "fixed")), file=sys.stderr)
    return rows


def report(name, rows, a):
    med = lambda k: float(np.median([r[k] for r in rows]))
    print(f"\n{name}: {len(rows)} images (median {med('pixels'):.0f} px), initial contour IoU {med('iou_initial'):.3f}, "
          f"energy {med('energy_initial'):.1f}")
    print("| protocol | method | time (median ms) | IoU with the tool (median) | energy A.1 (median) | iterations (median) |")
    print("|---|---|---|---|---|---|")
    for p, label in (("converged", "own convergence"), ("fixed", f"{a.iterations} iterations")):
        print(f"| {label} | toolframe | {med(p + '_ms_toolframe'):.2f} | {med(p + '_iou_toolframe'):.3f} | "
              f"{med(p + '_energy_toolframe'):.1f} | {med(p + '_iterations_toolframe'):.0f} |")
        print(f"| {label} | skimage | {med(p + '_ms_skimage'):.2f} | {med(p + '_iou_skimage'):.3f} | "
              f"{med(p + '_energy_skimage'):.1f} | {'<= 500, tol 1e-3' if p == 'converged' else a.iterations} |")
    for p in ("converged", "fixed"):
        ratio = med(p + "_ms_skimage") / med(p + "_ms_toolframe")
        per = float(np.median([r[p + "_ms_skimage"] / r[p + "_ms_toolframe"] for r in rows]))
        lower = sum(r[p + "_energy_toolframe"] < r[p + "_energy_skimage"] for r in rows)
        not_worse = sum(r[p + "_iou_toolframe"] >= r[p + "_iou_skimage"] for r in rows)
        d_iou = med(p + "_iou_toolframe") - med(p + "_iou_skimage")
        print(f"  {p}: speed ratio {ratio:.1f}x (of medians; per-image median {per:.1f}x), "
              f"50x {'met' if ratio >= 50 else 'NOT met'}; IoU median toolframe - skimage {d_iou:+.3f} "
              f"({'no worse' if d_iou >= 0 else 'WORSE'}), toolframe's IoU >= skimage's in {not_worse} of {len(rows)}; "
              f"toolframe's energy lower in {lower} of {len(rows)}; toolframe converged in "
              f"{sum(r[p + '_converged_toolframe'] for r in rows)} of {len(rows)}")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--dataset", required=True, help="a toolframe synth stereo-tip dataset")
    p.add_argument("--debug", required=True, help="toolframe stereo-tip --debug-dir of that dataset")
    p.add_argument("--bin", required=True, help="toolframe_levelset_compare")
    p.add_argument("--max", type=int, default=0, help="at most this many images per set (0: all)")
    p.add_argument("--json", default="")
    p.add_argument("--tol", type=float, default=1e-3, help="skimage's tolerance in the converged protocol")
    p.add_argument("--iterations", type=int, default=200, help="the fixed protocol's iteration count")
    p.add_argument("--repeat", type=int, default=3, help="calls per measurement (the median is reported)")
    p.add_argument("--margin", type=int, default=32, help="crops: px around the tool's bounding box")
    p.add_argument("--dilate", type=int, default=8, help="crops: the initial contour, the tool dilated by px")
    p.add_argument("--sets", default="windows,crops")
    a = p.parse_args()
    sets = {"windows": windows, "crops": crops}
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in a.sets.split(","):
            items = sets[name](a)
            if not items:
                print(f"error: no images for the set {name}", file=sys.stderr)
                return 2
            try:
                results[name] = compare(a, name, items, tmp)
            except RuntimeError as e:
                print(f"error: {e}", file=sys.stderr)
                return 1
    for name, rows in results.items():
        report(name, rows, a)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(results, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
