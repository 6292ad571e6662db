#!/usr/bin/env python3
"""Plots `toolframe sim reach --out DIR`: the tip's path seen from above with the obstacle (paper 4
Fig. 1: strict, relaxed with fixed beta, dynamic beta), and the tip error and clearance over time.
   scripts/plot_sim_reach.py DIR [OUT.png]   (default DIR/reach.png)
"""
import csv
import json
import sys
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt


def main():
    d = Path(sys.argv[1])
    out = Path(sys.argv[2]) if len(sys.argv) > 2 else d / "reach.png"
    report = json.loads((d / "report.json").read_text())
    setup = report["setup"]
    fig, (ax0, ax1, ax2) = plt.subplots(1, 3, figsize=(15, 4.6))
    c = setup["obstacle_centre_m"]
    ax0.add_patch(plt.Circle((c[0], c[1]), setup["obstacle_radius_m"], color="tab:red", alpha=0.5,
                             label="obstacle"))
    ax0.add_patch(plt.Circle((c[0], c[1]), setup["obstacle_radius_m"] + setup["required_clearance_m"],
                             color="tab:red", fill=False, ls=":", label="required clearance"))
    t = setup["target_m"]
    ax0.plot(t[0], t[1], "g*", ms=14, label="target")
    for run in report["runs"]:
        rows = list(csv.DictReader(open(d / f"trace-{run['run']}.csv")))
        x = [float(r["tip_x_m"]) for r in rows]
        y = [float(r["tip_y_m"]) for r in rows]
        time = [float(r["time_s"]) for r in rows]
        err = [1000 * float(r["tip_error_m"]) for r in rows]
        clr = [1000 * float(r["clearance_m"]) for r in rows]
        ax0.plot(x, y, label=run["run"])
        ax1.semilogy(time, [max(e, 1e-3) for e in err], label=run["run"])
        ax2.plot(time, clr, label=run["run"])
    ax0.set_aspect("equal")
    ax0.set_xlabel("x (m)")
    ax0.set_ylabel("y (m)")
    ax0.set_title("tip path, seen from above")
    ax0.legend(fontsize=7)
    ax1.set_xlabel("time (s)")
    ax1.set_ylabel("tip error (mm)")
    ax1.set_title("distance of the true tip to the target")
    ax1.grid(True, which="both", alpha=0.3)
    ax2.axhline(1000 * setup["required_clearance_m"], color="k", ls=":", label="required")
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("clearance (mm)")
    ax2.set_title("arm and tool to the obstacle's surface")
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
