#!/usr/bin/env python3
"""Plots `toolframe sim visual-servo --out DIR`: the true tip's image error and 3D error over time,
with the visual re-estimate and feed-forward on the tool file (paper 2 sec. VI).
   scripts/plot_sim_servo.py DIR [OUT.png]   (default DIR/servo.png)
"""
import csv
import sys
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt


def main():
    d = Path(sys.argv[1])
    out = Path(sys.argv[2]) if len(sys.argv) > 2 else d / "servo.png"
    fig, (a0, a1) = plt.subplots(1, 2, figsize=(11, 4))
    for name in ("visual", "feed-forward"):
        rows = list(csv.DictReader(open(d / f"trace-{name}.csv")))
        t = [float(r["time_s"]) for r in rows]
        a0.semilogy(t, [float(r["image_error_px"]) for r in rows], label=name)
        a1.semilogy(t, [1000 * float(r["error_m"]) for r in rows], label=name)
    a0.set_xlabel("time (s)")
    a0.set_ylabel("true tip to target in the image (px)")
    a1.set_xlabel("time (s)")
    a1.set_ylabel("true tip to target, 3D (mm)")
    for a in (a0, a1):
        a.grid(True, which="both", alpha=0.3)
        a.legend()
    fig.suptitle("sim visual-servo: virtual springs, tool file 2 cm off")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
