#!/usr/bin/env python3
"""Draws `toolframe sim pencil`'s first trial like paper 1 Fig. 16: the surface under the tip and
the hand's commanded height along the stroke, and the force the pencil carries against the
exploration's mean (the target). Usage: plot_sim_pencil.py DIR OUT.png"""
import csv
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    d, out = sys.argv[1], sys.argv[2]
    rows = list(csv.DictReader(open(f"{d}/trace.csv")))
    trial = json.load(open(f"{d}/report.json"))["trials"][0]
    x = [float(r["x_m"]) * 100 for r in rows]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax1.plot(x, [float(r["surface_z_m"]) * 1000 for r in rows], "k-", lw=2, alpha=0.5,
             label="surface under the tip (unknown to the controller)")
    ax1.plot(x, [(float(r["hand_z_m"]) - 0.15) * 1000 for r in rows], "b-", lw=1,
             label="hand height - pencil length (the action)")
    ax1.set_ylabel("height, mm")
    ax1.legend(loc="best", fontsize=8)
    ax1.set_title(f"sim pencil: slope {trial['slope_deg']:.1f} deg, a 3 mm bump, "
                  f"{trial['touched_sensors']} of 8 sensors touched")
    ax2.plot(x, [float(r["tip_force_n"]) for r in rows], "r-", lw=1, label="force on the pencil")
    ax2.axhline(trial["target_force_n"], color="k", ls="--", lw=0.8,
                label="target (the exploration's mean state)")
    ax2.set_ylabel("N")
    ax2.set_xlabel("along the stroke, cm")
    ax2.set_ylim(bottom=0)
    ax2.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main()
