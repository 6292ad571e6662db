#!/usr/bin/env python3
"""Where a two-ended tool's motion-tip detections lie relative to its working ends (docs/motion-tip.md,
"Why the end's middle"):

  scripts/motion_tip_end_breakdown.py DATASET DETECTIONS.jsonl

For every robot frame with a visible tip and a visible second end (truth.json's other_tips: a
hammer's peen, a mallet's second face), the first candidate's error against the nearer end, split
along the head's axis (positive: beyond that end, away from the other) and across it; then the
medians, and the share of frames with the first candidate, or any recorded candidate (run the
detector with --robot-candidates 10 to record more), within 8 px of an end. Standard library only."""
import json
import math
import statistics
import sys


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    dataset, detections = sys.argv[1:3]
    truth = {t["id"]: t for t in json.load(open(dataset + "/truth.json"))["frames"]}
    along, across, first_near, any_near = [], [], 0, 0
    for line in open(detections):
        d = json.loads(line)
        cands = d.get("candidates") or []
        t = truth.get(d["frame"])
        if not cands or not t or not t.get("tip_visible"):
            continue
        others = [o for o in t.get("other_tips", []) if o.get("tip_visible")]
        if not others:
            continue
        a = t["tip_px"]["image"]
        b = others[0]["tip_px"]["image"]
        p = cands[0]["px"]
        # The nearer end, and the head's axis pointing from the other end to it.
        if math.dist(p, b) < math.dist(p, a):
            a, b = b, a
        length = math.dist(a, b)
        ux, uy = (a[0] - b[0]) / length, (a[1] - b[1]) / length
        ex, ey = p[0] - a[0], p[1] - a[1]
        along.append(ex * ux + ey * uy)
        across.append(abs(-ex * uy + ey * ux))
        ends = [t["tip_px"]["image"]] + [o["tip_px"]["image"] for o in others]
        first_near += min(math.dist(p, e) for e in ends) < 8
        any_near += any(min(math.dist(c["px"], e) for e in ends) < 8 for c in cands)
    n = len(along)
    if n == 0:
        sys.exit("no frame with two visible ends and a candidate")
    print(f"frames {n}: along median {statistics.median(along):.1f} px, "
          f"across median {statistics.median(across):.1f} px")
    print(f"within 8 px of an end: first candidate {100 * first_near / n:.0f} %, "
          f"any candidate {100 * any_near / n:.0f} %")


if __name__ == "__main__":
    main()
