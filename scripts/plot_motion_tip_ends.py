#!/usr/bin/env python3
"""A contact sheet of a motion-tip sequence with its truth's working ends and the detections
(docs/motion-tip.md, "Tools with two working ends"): magenta circle the tip (a hammer's face),
green square each of other_tips (its peen, a mallet's second face), red when hidden; cyan cross
the chosen candidate.

  scripts/plot_motion_tip_ends.py DATASET DETECTIONS.jsonl OUT.png [--frames 8] [--half 110]
"""
import argparse
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dataset")
    p.add_argument("detections")
    p.add_argument("out")
    p.add_argument("--frames", type=int, default=8, help="frames shown, evenly spaced")
    p.add_argument("--half", type=int, default=110, help="half the crop's width, px")
    a = p.parse_args()
    truth = json.load(open(a.dataset + "/truth.json"))["frames"]
    manifest = {f["id"]: f for f in json.load(open(a.dataset + "/dataset.json"))["frames"]}
    dets = {}
    for line in open(a.detections):
        d = json.loads(line)
        dets[d["frame"]] = d
    chosen = truth[:: max(1, len(truth) // a.frames)][: a.frames]
    cols = 4
    rows = (len(chosen) + cols - 1) // cols
    fig, axs = plt.subplots(rows, cols, figsize=(4 * cols, 3.2 * rows), squeeze=False)
    for ax in axs.flat:
        ax.axis("off")
    for ax, f in zip(axs.flat, chosen):
        img = mpimg.imread(a.dataset + "/" + manifest[f["id"]]["files"]["image"])
        tx, ty = f["tip_px"]["image"]
        ax.imshow(img)
        ax.set_xlim(tx - a.half, tx + a.half)
        ax.set_ylim(ty + 0.75 * a.half, ty - 0.75 * a.half)
        ax.plot(tx, ty, "o", mfc="none", mec="m" if f["tip_visible"] else "r", ms=12, mew=2)
        for o in f.get("other_tips", []):
            ox, oy = o["tip_px"]["image"]
            ax.plot(ox, oy, "s", mfc="none", mec="lime" if o["tip_visible"] else "r", ms=12, mew=2)
        d = dets.get(f["id"])
        if d and d["candidates"]:
            ax.plot(*d["candidates"][0]["px"], "c+", ms=16, mew=2.5)
        ax.set_title("frame " + f["id"], fontsize=10)
    plt.tight_layout()
    plt.savefig(a.out, dpi=70)
    return 0


if __name__ == "__main__":
    sys.exit(main())
