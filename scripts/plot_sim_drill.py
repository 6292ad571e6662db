#!/usr/bin/env python3
"""Plots `toolframe sim drill --out DIR`: the placement error in the block's plane against the
grasp's rotation, with the nominal tool frame and with the true one (paper 1 sec. 4.2).
   scripts/plot_sim_drill.py DIR [OUT.png]   (default DIR/drill.png)
"""
import csv
import sys
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt


def main():
    d = Path(sys.argv[1])
    out = Path(sys.argv[2]) if len(sys.argv) > 2 else d / "drill.png"
    rows = list(csv.DictReader(open(d / "grasps.csv")))
    rot = [float(r["rotation_deg"]) for r in rows]
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    ax.semilogy(rot, [1000 * float(r["nominal_error_m"]) for r in rows], "o", label="nominal frame (no per-grasp estimate)")
    est = [(float(r["rotation_deg"]), 1000 * float(r["estimated_error_m"]))
           for r in rows if r.get("estimated_error_m")]
    if est:
        ax.semilogy([e[0] for e in est], [e[1] for e in est], "^", label="stereo-tip estimate")
    ax.semilogy(rot, [1000 * float(r["true_error_m"]) for r in rows], "s", label="true tool frame")
    ax.axhline(3, color="k", ls=":", label="target for the estimated frame (3 mm)")
    ax.set_xlabel("grasp rotation from the nominal frame (deg)")
    ax.set_ylabel("placement error in the block's plane (mm)")
    ax.set_title(f"sim drill: {len(rows)} grasps")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="center right")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
