#!/usr/bin/env python3
"""The strongest motion-tip candidate of every frame as a trajectory over one frame of the video.

usage: plot_motion_tip_track.py DATASET DETECTIONS.jsonl OUT.png [--frame ID] [--strip N]

DATASET is a mono dataset (e.g. from `toolframe dataset from-video`), DETECTIONS the output of
`toolframe motion-tip`. The picture: left, the chosen frame (default: the middle one) with every
frame's strongest candidate as a dot coloured by time and joined in order; right, N frames
(default 4) with their candidates (circle = scale, the strongest yellow).
"""
import argparse
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402


def main():
    p = argparse.ArgumentParser()
    p.add_argument("dataset")
    p.add_argument("detections")
    p.add_argument("out")
    p.add_argument("--frame", default=None)
    p.add_argument("--strip", type=int, default=4)
    a = p.parse_args()
    manifest = json.load(open(os.path.join(a.dataset, "dataset.json")))
    files = {f["id"]: f["files"]["image"] for f in manifest["frames"]}
    dets = [json.loads(line) for line in open(a.detections) if line.strip()]
    ids = [d["frame"] for d in dets]
    frame = a.frame or ids[len(ids) // 2]
    pts = [(i, d["candidates"][0]["px"]) for i, d in enumerate(dets) if d["candidates"]]
    fig = plt.figure(figsize=(14, 6))
    ax = fig.add_axes([0.0, 0.0, 0.55, 1.0])
    ax.imshow(mpimg.imread(os.path.join(a.dataset, files[frame])))
    if pts:
        xs = [q[1][0] for q in pts]
        ys = [q[1][1] for q in pts]
        sc = ax.scatter(xs, ys, c=[q[0] for q in pts], cmap="plasma", s=10)
        fig.colorbar(sc, ax=ax, fraction=0.03, pad=0.01, label="frame")
    ax.set_title(f"strongest candidate per frame ({len(pts)} of {len(dets)} frames), over frame {frame}")
    ax.axis("off")
    n = max(1, a.strip)
    picks = [dets[int(k * (len(dets) - 1) / max(1, n - 1))] for k in range(n)]
    for k, d in enumerate(picks):
        sub = fig.add_axes([0.56 + 0.22 * (k % 2), 0.5 - 0.5 * (k // 2) + 0.02, 0.21, 0.45])
        sub.imshow(mpimg.imread(os.path.join(a.dataset, files[d["frame"]])))
        for j, c in enumerate(d["candidates"]):
            sub.add_patch(plt.Circle(c["px"], max(2.0, c["scale_px"]), fill=False, lw=1.5,
                                     color="yellow" if j == 0 else "magenta"))
        sub.set_title(f"frame {d['frame']}: {len(d['candidates'])} candidates", fontsize=8)
        sub.axis("off")
    fig.savefig(a.out, dpi=80)


if __name__ == "__main__":
    main()
