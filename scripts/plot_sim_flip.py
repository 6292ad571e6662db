#!/usr/bin/env python3
"""Draws `toolframe sim flip`'s first flap for one or more runs (paper 3 Fig. 7's alignment over
time, with the flap's angle, the contact's error on the skin and the normal force), the camera's
blind phase shaded. Usage: plot_sim_flip.py OUT.png LABEL=DIR [LABEL=DIR ...]"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    out, runs = sys.argv[1], [a.split("=", 1) for a in sys.argv[2:]]
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    colours = ["b", "g", "darkorange", "r", "m"]
    shaded = False
    for (label, d), c in zip(runs, colours):
        rows = [r for r in csv.DictReader(open(f"{d}/trace.csv")) if int(r["phase"]) >= 2]
        t = [float(r["time_s"]) for r in rows]
        if not shaded:  # the first run's blind frames (the camera sees the flap edge-on)
            blind = [float(r["time_s"]) for r in rows if r["phase"] == "3" and r["visible"] == "0"]
            for ax in axes:
                for b in blind:
                    ax.axvspan(b - 0.05, b + 0.05, color="0.85", lw=0)
            shaded = True
        axes[0].plot(t, [float(r["flap_deg"]) for r in rows], c, lw=1, label=label)
        axes[1].plot(t, [float(r["alignment_deg"]) for r in rows], c, lw=1, label=label)
        axes[2].plot(t, [float(r["contact_error_mm"]) if r["contact_error_mm"] != "nan" else
                         float("nan") for r in rows], c, lw=1, label=label)
        axes[3].plot(t, [float(r["force_n"]) for r in rows], c, lw=1, label=label)
    axes[0].set_ylabel("flap angle, deg")
    axes[1].set_ylabel("angle(n, n_f), deg")
    axes[1].axhline(5, color="k", ls=":", lw=0.8)
    axes[1].set_ylim(0, 30)
    axes[2].set_ylabel("contact from pad centre, mm")
    axes[2].axhline(2, color="k", ls=":", lw=0.8)
    axes[3].set_ylabel("normal force, N")
    axes[3].set_xlabel("time since the flip began, s (negative: phase 2, the contact held)")
    axes[0].legend(loc="upper left", fontsize=8)
    fig.suptitle("sim flip, the first flap (grey: the camera blind, the flap edge-on)")
    fig.tight_layout()
    fig.savefig(out, dpi=100)


if __name__ == "__main__":
    main()
