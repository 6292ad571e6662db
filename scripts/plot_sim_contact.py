#!/usr/bin/env python3
"""Draws `toolframe sim contact`'s traces (DIR/trace-<object>.csv): the smoothed pressure against
the target and the centre of pressure's distance from the array's centre, per object, like paper
4's Fig. 8. Usage: plot_sim_contact.py DIR OUT.png"""
import csv
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    d, out = sys.argv[1], sys.argv[2]
    report = json.load(open(f"{d}/report.json"))
    target = report["setup"]["target_kpa"]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for obj in ["rigid-pen", "foam-box", "soft-ball"]:
        rows = list(csv.DictReader(open(f"{d}/trace-{obj}.csv")))
        t = [float(r["time_s"]) for r in rows]
        ax1.plot(t, [float(r["smoothed_kpa"]) for r in rows], label=obj, lw=1)
        cop = [(float(r["cop_x_tactel"]) ** 2 + float(r["cop_y_tactel"]) ** 2) ** 0.5
               if float(r["area_tactels"]) > 0 else float("nan") for r in rows]
        ax2.plot(t, cop, label=obj, lw=1)
    ax1.axhline(target, color="k", ls="--", lw=0.8, label="target")
    ax1.set_ylabel("pressure (10-sample mean), kPa")
    ax1.legend(loc="upper right")
    ax2.set_ylabel("COP from the centre, tactels")
    ax2.set_xlabel("time since contact, s")
    ax2.set_yscale("log")
    ax1.set_title("sim contact: position and pressure control, P = diag(1, 1, 1, 0, 0, 0) (first trial)")
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main()
