#!/usr/bin/env python3
"""Draws `toolframe sim edge`'s first cable: the cable's centre line and the path of the array's
centre in the table plane (paper 4 Fig. 10's estimated shape), and the lateral and angle errors
over time. Usage: plot_sim_edge.py DIR OUT.png"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    d, out = sys.argv[1], sys.argv[2]
    cable = list(csv.DictReader(open(f"{d}/cable.csv")))
    trace = list(csv.DictReader(open(f"{d}/trace.csv")))
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    ax1.plot([float(c["x_m"]) * 100 for c in cable], [float(c["y_m"]) * 100 for c in cable],
             "k-", lw=4, alpha=0.4, label="cable (truth)")
    ax1.plot([float(t["sensor_x_m"]) * 100 for t in trace],
             [float(t["sensor_y_m"]) * 100 for t in trace], "b-", lw=1,
             label="array centre (the shape found by touch)")
    ax1.set_aspect("equal")
    ax1.set_xlabel("x, cm (base frame)")
    ax1.set_ylabel("y, cm")
    ax1.legend(loc="best", fontsize=8)
    t = [float(r["time_s"]) for r in trace]
    ax2.plot(t, [float(r["lateral_error_m"]) * 1000 for r in trace], "b-", lw=1,
             label="lateral error, mm")
    ax2.plot(t, [float(r["angle_error_deg"]) for r in trace], "r-", lw=1,
             label="angle to the tangent, deg")
    ax2.set_xlabel("time since contact, s")
    ax2.legend(loc="upper right", fontsize=8)
    ax2.set_ylim(bottom=0)
    fig.suptitle("sim edge: following a cable of unknown shape, P = diag(1, 1, 1, 0, 0, 1), "
                 "V_ext along y")
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main()
