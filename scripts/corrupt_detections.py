#!/usr/bin/env python3
"""Replace a share of motion-tip detections by uniformly random false ones (issue 6's robustness
check of the 3D estimate): the strongest candidate of that share of the found frames moves to a
random pixel of the image.

usage: corrupt_detections.py IN.jsonl OUT.jsonl --share 0.3 --seed S --width 640 --height 480
"""
import argparse
import json
import random


def main():
    p = argparse.ArgumentParser()
    p.add_argument("inp")
    p.add_argument("out")
    p.add_argument("--share", type=float, default=0.3)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=480)
    a = p.parse_args()
    rng = random.Random(a.seed)
    recs = [json.loads(line) for line in open(a.inp) if line.strip()]
    found = [r for r in recs if r["candidates"]]
    for r in rng.sample(found, int(round(a.share * len(found)))):
        r["candidates"][0]["px"] = [rng.uniform(0, a.width - 1), rng.uniform(0, a.height - 1)]
        r["candidates"][0]["centre_px"] = r["candidates"][0]["px"]
    with open(a.out, "w") as f:
        for r in recs:
            f.write(json.dumps(r) + "\n")


if __name__ == "__main__":
    main()
