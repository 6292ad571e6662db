#!/usr/bin/env python3
"""Plots of a stereo-tip evaluation (docs/stereo-tip.md): the ROC of the aspect-ratio threshold, like
paper 1's Fig. 11, and the tip and axis errors.

  scripts/plot_roc.py --roc OUT/roc.csv --eval OUT/eval.json --out FIGURE.png [--title T]

roc.csv comes from `toolframe eval roc`, eval.json from `toolframe eval stereo-tip --out`.
"""
import argparse
import csv
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--roc", required=True)
    p.add_argument("--eval", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--title", default="")
    a = p.parse_args()
    try:
        with open(a.roc) as f:
            rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
        with open(a.eval) as f:
            ev = json.load(f)
    except (OSError, ValueError, KeyError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if not rows:
        print(f"error: {a.roc}: no rows", file=sys.stderr)
        return 2
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.3))
    th = [r["threshold"] for r in rows]
    sr = [100 * r["success_rate"] for r in rows]
    fp = [100 * r["false_positive_rate"] for r in rows]
    ax[0].plot(fp, sr, "o-", ms=3)
    for r in rows:
        if abs(r["threshold"] * 10 - round(r["threshold"] * 10)) < 1e-6 and round(r["threshold"] * 10) % 4 == 0:
            ax[0].annotate(f"{r['threshold']:.1f}", (100 * r["false_positive_rate"], 100 * r["success_rate"]),
                           textcoords="offset points", xytext=(4, -10), fontsize=7)
    ax[0].set_xlabel("false positives, % of frames without a visible tip")
    ax[0].set_ylabel("success, % of frames with a visible tip")
    ax[0].set_title("ROC over the aspect-ratio threshold")
    ax[0].set_xlim(-2, max(10, max(fp) + 5))
    ax[0].set_ylim(0, 100)
    ax[0].grid(alpha=0.3)
    ax[1].plot(th, sr, label="success")
    ax[1].plot(th, fp, label="false positives")
    ax[1].plot(th, [100 * (r["wrong_position"] + r["wrong_orientation"]) / max(1, r["success"] + r["not_found"] + r["wrong_position"] + r["wrong_orientation"]) for r in rows], label="wrong position or orientation")
    ax[1].axvline(ev.get("aspect_threshold", 2.0), color="grey", ls=":", lw=1)
    ax[1].set_xlabel("aspect-ratio threshold")
    ax[1].set_ylabel("%")
    ax[1].legend(fontsize=8)
    ax[1].grid(alpha=0.3)
    tips = [f["tip_error_mm"] for f in ev["frames"] if "tip_error_mm" in f]
    axes = [f["axis_error_deg"] for f in ev["frames"] if "axis_error_deg" in f]
    if tips:
        ax[2].hist([min(t, 20) for t in tips], bins=40, range=(0, 20), alpha=0.7, label="tip error, mm")
        ax[2].hist([min(t, 20) for t in axes], bins=40, range=(0, 20), alpha=0.5, label="axis error, deg")
        ax[2].axvline(sorted(tips)[len(tips) // 2], color="C0", ls="--", lw=1)
        ax[2].axvline(sorted(axes)[len(axes) // 2], color="C1", ls="--", lw=1)
    ax[2].set_title(f"errors of found frames (n={len(tips)}; > 20 shown at 20)")
    ax[2].legend(fontsize=8)
    if a.title:
        fig.suptitle(a.title)
    fig.tight_layout()
    fig.savefig(a.out, dpi=90)
    return 0


if __name__ == "__main__":
    sys.exit(main())
