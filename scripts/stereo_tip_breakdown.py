#!/usr/bin/env python3
"""Where stereo-tip succeeds and fails on a synthetic dataset (docs/stereo-tip.md, "What fails"):
success by the bit's image direction, the bit's measured width per outcome (check iv), and the
tip error split along the bit, across it and in depth.

  toolframe eval stereo-tip --dataset D --detections O/detections.jsonl --out E
  scripts/stereo_tip_breakdown.py --dataset D --detections O/detections.jsonl --eval E/eval.json

Needs numpy (Debian python3-numpy, scripts/setup.sh)."""
import argparse
import json
import math
import os
import re

import numpy as np


def focal_px(dataset):
    """fx of K1 in the dataset's stereo calibration (OpenCV YAML)."""
    manifest = json.load(open(os.path.join(dataset, "dataset.json")))
    sensor = next(s for s in manifest["sensors"].values() if s["type"] == "stereo")
    text = open(os.path.join(dataset, sensor["calibration"])).read()
    match = re.search(r"K1:.*?data:\s*\[\s*([-+0-9.eE]+)", text, re.S)
    return float(match.group(1))


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--dataset", required=True)
    parser.add_argument("--detections", required=True)
    parser.add_argument("--eval", required=True, help="eval.json of toolframe eval stereo-tip")
    args = parser.parse_args()
    f = focal_px(args.dataset)
    truth = {t["id"]: t for t in json.load(open(os.path.join(args.dataset, "truth.json")))["frames"]}
    outcome = {e["frame"]: e["outcome"] for e in json.load(open(args.eval))["frames"]}
    detections = [json.loads(line) for line in open(args.detections)]

    print("success by the bit's image direction (degrees from the image rows):")
    bins = {}
    for frame_id, t in truth.items():
        if not t["tip_visible"]:
            continue
        p, a = np.array(t["tip_in_camera"]), np.array(t["axis_in_camera"])
        q = p + 0.05 * a
        du, dv = q[0] / q[2] - p[0] / p[2], q[1] / q[2] - p[1] / p[2]
        angle = abs(math.degrees(math.atan2(dv, du))) % 180
        b = int(min(angle, 180 - angle) // 15) * 15
        ok, n = bins.get(b, (0, 0))
        bins[b] = (ok + (outcome.get(frame_id) == "success"), n + 1)
    for b in sorted(bins):
        ok, n = bins[b]
        print(f"  {b:2d}-{b + 15:2d}: {ok}/{n}")

    print("the bit's width (the second point's rectangle at the tip's depth), mm, per outcome:")
    widths = {}
    for d in detections:
        if not d.get("aspect_ratio") or "tip_in_camera" not in d:
            continue
        span = np.linalg.norm(np.array(d["tip_px"]["left"]) - np.array(d["second_px"]["left"]))
        w = span / d["aspect_ratio"] * d["tip_in_camera"][2] / f * 1000.0
        widths.setdefault(outcome.get(d["frame"], "?"), []).append(w)
    for k, v in sorted(widths.items()):
        v = np.array(v)
        print(f"  {k}: n {len(v)}, median {np.median(v):.1f}, p95 {np.percentile(v, 95):.1f}, "
              f"max {v.max():.1f}")

    print("tip error of found frames with a visible tip, mm (median):")
    rows = []
    for d in detections:
        t = truth[d["frame"]]
        if d["status"] != "found" or not t["tip_visible"]:
            continue
        e = np.array(d["tip_in_camera"]) - np.array(t["tip_in_camera"])
        a = np.array(t["axis_in_camera"])
        along = e.dot(a)
        rows.append((along, np.linalg.norm(e - along * a), e[2]))
    if rows:
        r = np.array(rows) * 1000.0
        print(f"  along the bit {np.median(r[:, 0]):.2f}, across it {np.median(r[:, 1]):.2f}, "
              f"depth (z) {np.median(r[:, 2]):.2f} (n {len(r)})")


if __name__ == "__main__":
    main()
