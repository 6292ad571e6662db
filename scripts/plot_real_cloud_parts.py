#!/usr/bin/env python3
"""One real cloud's normal-histogram segmentation (`toolframe flap`) as a figure, with a plane per part.

usage: plot_real_cloud_parts.py --cloud CLOUD.pcd --overlay OVERLAYS/ID.png --out FIG.png
                                [--records OUT/flap.jsonl] [--frame ID] [--title TEXT]

`toolframe flap --overlays DIR` writes one PNG per frame coloured by part (part k in the k-th colour
of PART_RGB below, white = the tool's points in no part, anything else = other points); its records
(flap.jsonl) carry the frame's normal histogram but only two of the parts' planes (the handle and
flap roles). This script reads each part's pixels back from the overlay's exact colours, takes those
pixels' points from the organized PCD (ascii, binary or binary_compressed; the LZF decoder is below)
and fits planes: SVD (PCA) least squares, reweighted like toolframe's FitPlane (Tukey, c = 3 x 1.4826
MAD, at least 1 mm, 4 iterations; normal toward the camera). The table gives per part its plane (what
toolframe's records carry for the handle and flap roles; checked against them on stderr) with its
point count, inlier share, RMS of the inliers' and of all points' distances, and centroid.

A histogram blob is a normal direction, shared by parallel faces of several objects. toolframe keeps
only each blob's largest connected region (FlapOptions::largest_region: 4-neighbours on the pixel
grid, depth steps below --max-depth-jump-m) as the part, and the blob's other points are white in
the overlay, so each part colour should be one 4-connected pixel region. The script checks that
(needs scipy; on stderr). If a part's colour has several 4-connected regions (an overlay written
without the largest-region step), the table also lists the part's largest regions (k.r) and their
planes, since one plane through several surfaces is meaningless (its "RMS all" is then large).

The figure: left the overlay with the parts (and regions, if any) numbered, right the histogram of
the normals' (x, y) components (log colour, oriented like the image: up in the picture = -y) with the
parts' (X) and regions' (o) plane normals on it, below the table. The table is also printed
(markdown) on stdout.
--records defaults to ../flap.jsonl next to the overlays folder, --frame to the overlay's file name.
"""
import argparse
import json
import os
import struct
import sys

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402
from PIL import Image  # noqa: E402

# lib/toolframe/articulation/flap.cpp WriteOverlay (OpenCV BGR there), as RGB.
PART_RGB = [(30, 90, 200), (240, 210, 30), (60, 200, 60), (200, 60, 200), (230, 40, 40)]
PART_NAMES = ["blue", "yellow", "green", "magenta", "red"]


def lzf_decompress(src, out_len):
    """liblzf's lzf_decompress (PCL's binary_compressed data), pure Python."""
    out = bytearray(out_len)
    ip = op = 0
    n = len(src)
    while ip < n:
        ctrl = src[ip]
        ip += 1
        if ctrl < 32:  # a literal run of ctrl + 1 bytes
            ln = ctrl + 1
            if ip + ln > n or op + ln > out_len:
                raise ValueError("LZF: literal run past the end")
            out[op:op + ln] = src[ip:ip + ln]
            ip += ln
            op += ln
        else:  # a back reference: length (ctrl >> 5) + 2, offset 13 bits + 1
            ln = ctrl >> 5
            if ln == 7:
                ln += src[ip]
                ip += 1
            ref = op - ((ctrl & 0x1F) << 8) - src[ip] - 1
            ip += 1
            ln += 2
            if ref < 0 or op + ln > out_len:
                raise ValueError("LZF: bad back reference")
            if ref + ln <= op:
                out[op:op + ln] = out[ref:ref + ln]
            else:  # overlapping: byte by byte (a repeated pattern)
                for k in range(ln):
                    out[op + k] = out[ref + k]
            op += ln
    if op != out_len:
        raise ValueError(f"LZF: {op} bytes decoded, the header says {out_len}")
    return bytes(out)


_NUMPY_TYPE = {("F", 4): "<f4", ("F", 8): "<f8", ("U", 1): "u1", ("U", 2): "<u2", ("U", 4): "<u4",
               ("I", 1): "i1", ("I", 2): "<i2", ("I", 4): "<i4", ("U", 8): "<u8", ("I", 8): "<i8"}


def read_pcd(path):
    """(xyz float64 N x 3 with NaN for no return, width, height) of a PCD v0.7 file."""
    raw = open(path, "rb").read()
    header, pos = {}, 0
    while True:
        end = raw.index(b"\n", pos)
        line = raw[pos:end].decode("ascii").strip()
        pos = end + 1
        if not line or line.startswith("#"):
            continue
        key, *values = line.split()
        header[key.upper()] = values
        if key.upper() == "DATA":
            break
    fields, types = header["FIELDS"], header["TYPE"]
    sizes = [int(s) for s in header["SIZE"]]
    counts = [int(c) for c in header.get("COUNT", ["1"] * len(fields))]
    width, height = int(header["WIDTH"][0]), int(header["HEIGHT"][0])
    n = int(header.get("POINTS", [width * height])[0])
    names = [f if f != "_" else f"_pad{i}" for i, f in enumerate(fields)]
    dtype = np.dtype([(f, _NUMPY_TYPE[(t, s)], (c,)) if c > 1 else (f, _NUMPY_TYPE[(t, s)])
                      for f, s, t, c in zip(names, sizes, types, counts)])
    kind = header["DATA"][0].lower()
    if kind == "ascii":
        values = np.loadtxt(raw[pos:].decode("ascii").splitlines(), dtype=np.float64, ndmin=2)
        columns = np.cumsum([0] + counts)
        xyz = np.stack([values[:, columns[names.index(a)]] for a in "xyz"], 1)
    elif kind == "binary":  # array of structures
        arr = np.frombuffer(raw, dtype, count=n, offset=pos)
        xyz = np.stack([arr[a] for a in "xyz"], 1)
    elif kind == "binary_compressed":  # LZF of a structure of arrays (each field's n values in turn)
        csize, usize = struct.unpack("<II", raw[pos:pos + 8])
        data = lzf_decompress(raw[pos + 8:pos + 8 + csize], usize)
        offset, columns = 0, {}
        for f, s, t, c in zip(names, sizes, types, counts):
            columns[f] = np.frombuffer(data, _NUMPY_TYPE[(t, s)], count=n * c, offset=offset)
            offset += n * s * c
        xyz = np.stack([columns[a] for a in "xyz"], 1)
    else:
        raise ValueError(f"{path}: unknown DATA {kind}")
    return xyz.astype(np.float64), width, height


def fit_plane(points, iterations=4):
    """SVD plane of all points, then toolframe's Tukey-reweighted refit; a dict of the results."""
    mean = points.mean(0)
    _, _, vt = np.linalg.svd(points - mean, full_matrices=False)
    normal = vt[2] if vt[2] @ mean < 0 else -vt[2]
    dist = (points - mean) @ normal
    fit = {"normal": normal, "centroid": mean, "rms_all_m": float(np.sqrt(np.mean(dist ** 2)))}
    w = np.ones(len(points))
    for _ in range(iterations + 1):
        m = (w[:, None] * points).sum(0) / w.sum()
        d = points - m
        cov = (w[:, None] * d).T @ d / w.sum()
        _, evec = np.linalg.eigh(cov)
        nr = evec[:, 0] if evec[:, 0] @ m < 0 else -evec[:, 0]
        res = np.abs(d @ nr)
        c = max(3.0 * 1.4826 * np.median(res), 0.001)
        u = res / c
        w = np.where(u < 1, (1 - u ** 2) ** 2, 0.0)
        inl = u < 1
    fit.update(robust_normal=nr, inliers=int(inl.sum()), rms_inliers_m=float(np.sqrt(np.mean(res[inl] ** 2))),
               robust_rms_all_m=float(np.sqrt(np.mean(res ** 2))))
    return fit


def regions_of(mask):
    """(number of 4-connected pixel regions of a mask, their sizes and masks largest first), or None
    without scipy."""
    try:
        from scipy import ndimage
    except ImportError:
        return None
    labels, k = ndimage.label(mask)  # the default structure: 4-neighbours, as toolframe's regions
    sizes = np.bincount(labels.ravel())[1:]
    order = np.argsort(-sizes)
    return k, [(int(sizes[r]), labels == r + 1) for r in order]


def middle_pixel(mask):
    """A pixel of the mask near its middle (for a label)."""
    rows, cols = np.nonzero(mask)
    j = np.argmin((rows - np.median(rows)) ** 2 + (cols - np.median(cols)) ** 2)
    return cols[j], rows[j]


def describe(points):
    """The robust plane of some points as a table row's numbers."""
    fit = fit_plane(points)
    return {"normal": fit["robust_normal"], "points": len(points), "inliers": fit["inliers"],
            "rms_m": fit["rms_inliers_m"], "rms_all_m": fit["robust_rms_all_m"], "centroid": points.mean(0), "svd_normal": fit["normal"],
            "svd_rms_m": fit["rms_all_m"]}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--cloud", required=True, help="the frame's organized PCD")
    p.add_argument("--overlay", required=True, help="toolframe flap --overlays DIR/<frame>.png")
    p.add_argument("--out", required=True, help="the figure (PNG)")
    p.add_argument("--records", help="flap.jsonl (default: next to the overlays folder)")
    p.add_argument("--frame", help="the frame id in flap.jsonl (default: the overlay's name)")
    p.add_argument("--title", default=None)
    p.add_argument("--max-regions", type=int, default=3,
                   help="regions listed per part (largest first) when a part has several")
    p.add_argument("--min-region-fraction", type=float, default=0.05,
                   help="a region listed has at least this fraction of its part's points (and 300)")
    a = p.parse_args()
    records = a.records or os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(a.overlay))), "flap.jsonl")
    frame = a.frame or os.path.splitext(os.path.basename(a.overlay))[0]

    xyz, width, height = read_pcd(a.cloud)
    overlay = np.asarray(Image.open(a.overlay).convert("RGB"))
    if overlay.shape[:2] != (height, width):
        sys.exit(f"error: {a.overlay} is {overlay.shape[1]}x{overlay.shape[0]}, {a.cloud} {width}x{height}")
    record = None
    with open(records) as f:
        for line in f:
            r = json.loads(line)
            if r.get("frame") == frame:
                record = r
    if record is None:
        sys.exit(f"error: {records}: no record of frame {frame!r}")
    hist = record["histogram"]
    bins = hist["bins"]
    counts = np.asarray(hist["counts"], dtype=float).reshape(bins, bins)  # row = y bin, column = x bin

    flat = overlay.reshape(-1, 3)
    finite = np.isfinite(xyz).all(1)
    parts = []
    for k, rgb in enumerate(PART_RGB):
        sel = np.all(flat == np.array(rgb, np.uint8), 1) & finite
        if sel.sum() < 3:
            continue
        part = describe(xyz[sel])
        part["index"] = k
        part["regions"] = []
        part["pixel"] = middle_pixel(sel.reshape(height, width))
        found = regions_of(sel.reshape(height, width))
        if found is None:
            print(f"note: no scipy, part {k}'s connectivity is not checked", file=sys.stderr)
        elif found[0] > 1:
            k_regions, regions = found
            print(f"warning: part {k} has {k_regions} 4-connected pixel regions (largest {regions[0][0]} of "
                  f"{int(sel.sum())} pixels), not one: its regions are listed", file=sys.stderr)
            for size, m in regions:
                if size < max(300, a.min_region_fraction * sel.sum()):
                    break
                q = describe(xyz[m.ravel()])
                q["pixel"] = middle_pixel(m)
                part["regions"].append(q)
        parts.append(part)
    white = int(np.all(flat == 255, 1).sum())
    if len(parts) != record.get("parts", len(parts)):
        print(f"warning: {len(parts)} part colours in the overlay, the record says {record.get('parts')}",
              file=sys.stderr)

    # The record's two planes (the same robust fit in toolframe): a check that the colours were read right.
    for role in ("handle_plane_in_camera", "flap_plane_in_camera"):
        pl = record.get(role)
        if not pl or not parts:
            continue
        n = np.asarray(pl["normal"])
        best = min(parts, key=lambda q: abs(q["inliers"] - pl["inliers"]))
        ang = np.degrees(np.arccos(np.clip(best["normal"] @ n, -1, 1)))
        same = best["inliers"] == pl["inliers"] and ang < 0.01
        print(f"{'check' if same else 'warning'}: {role} ({pl['inliers']} inliers, rms {1000 * pl['rms_m']:.1f} mm) "
              f"{'=' if same else 'does not match'} part {best['index']} ({best['inliers']} inliers, "
              f"rms {1000 * best['rms_m']:.1f} mm), normals {ang:.2f} deg apart", file=sys.stderr)

    # The table (also on stdout, markdown): per part its plane, then its largest connected regions'.
    any_regions = any(q["regions"] for q in parts)
    header = ["part / region" if any_regions else "part", "plane normal (camera)", "points", "inliers", "RMS inliers", "RMS all",
              "centroid (camera), m"]

    def row(label, q):
        n, c = q["normal"], q["centroid"]
        return [label, f"({n[0]:+.3f}, {n[1]:+.3f}, {n[2]:+.3f})", f"{q['points']}",
                f"{100 * q['inliers'] / q['points']:.0f}%", f"{1000 * q['rms_m']:.1f} mm", f"{1000 * q['rms_all_m']:.1f} mm",
                f"({c[0]:+.2f}, {c[1]:+.2f}, {c[2]:.2f})"]

    rows, row_part = [], []
    for q in parts:
        rows.append(row(f"{q['index']} {PART_NAMES[q['index']]}" + (": whole part" if q["regions"] else ""), q))
        row_part.append((q["index"], True))
        for r, g in enumerate(q["regions"][:a.max_regions]):
            rows.append(row(f"{q['index']}.{r + 1} region", g))
            row_part.append((q["index"], False))
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for r in rows:
        print("| " + " | ".join(r) + " |")
    print(f"tool points in no part (white): {white}; tool points {record.get('tool_points')}", file=sys.stderr)

    table_h = 0.2 * (len(rows) + 1) + 0.1  # inches
    fig_h = 5.1 + table_h
    fig = plt.figure(figsize=(11.5, fig_h), dpi=100)
    gs = fig.add_gridspec(2, 2, width_ratios=[1.45, 1], height_ratios=[4.5, table_h], hspace=0.1 / fig_h * 10,
                          wspace=0.14, left=0.02, right=0.96, top=1 - 0.7 / fig_h, bottom=0.005)
    ax = fig.add_subplot(gs[0, 0])
    ax.imshow(overlay, interpolation="nearest")
    label_box = dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.75)
    for q in parts:
        labels = [(g["pixel"], f"{q['index']}.{r + 1}") for r, g in enumerate(q["regions"][:a.max_regions])]
        for pixel, text in labels or [(q["pixel"], f"{q['index']}")]:
            ax.text(*pixel, text, fontsize=8, color="black", ha="center", va="center", weight="bold", bbox=label_box)
    ax.set_axis_off()
    ax.set_title(("parts by colour, numbered by region" if any_regions else
                  "parts by colour (each a histogram blob's largest connected region)")
                 + "\nwhite: tool points in no part; dark: not kept by the crop", fontsize=9)
    ah = fig.add_subplot(gs[0, 1])
    shown = np.where(counts > 0, counts, np.nan)
    im = ah.imshow(shown, extent=(-1, 1, 1, -1), norm=LogNorm(vmin=1, vmax=max(2, counts.max())), cmap="viridis",
                   interpolation="nearest")
    ah.add_patch(plt.Circle((0, 0), 1, fill=False, color="0.5", lw=0.8))
    ah.set_xlim(-1.08, 1.08)  # room for the markers of normals at the rim
    ah.set_ylim(1.08, -1.08)
    for q in parts:
        c = np.array(PART_RGB[q["index"]]) / 255
        for r, g in enumerate(q["regions"][:a.max_regions]):
            ah.plot(g["normal"][0], g["normal"][1], "o", ms=9, mfc=c, mec="black", mew=1.0)
        ah.plot(q["normal"][0], q["normal"][1], "X", ms=11, mfc=c, mec="white", mew=1.2)
    ah.set_xlabel("normal x (camera)")
    ah.set_ylabel("normal y (camera; up in the picture = -y)")
    ah.set_title(f"{bins}x{bins} histogram of {int(counts.sum())} normals (log)\n"
                 + ("o: regions' planes, X: whole-part planes (part colour)" if any_regions
                    else "X: the parts' planes (part colour)"), fontsize=9)
    fig.colorbar(im, ax=ah, fraction=0.046, pad=0.03)
    at = fig.add_subplot(gs[1, :])
    at.set_axis_off()
    if rows:
        table = at.table(cellText=rows, colLabels=header, loc="upper center", cellLoc="center",
                         colWidths=[0.19, 0.21, 0.09, 0.07, 0.1, 0.1, 0.19])
        table.auto_set_font_size(False)
        table.set_fontsize(8.5)
        for (i, (k, whole)) in enumerate(row_part):
            shade = np.array(PART_RGB[k]) / 255 * (0.6 if whole else 0.3) + (0.4 if whole else 0.7)
            table[(i + 1, 0)].set_facecolor(shade)
            if whole:
                for j in range(len(header)):
                    table[(i + 1, j)].get_text().set_weight("bold")
    else:
        at.text(0.5, 0.5, "no parts", ha="center")
    fig.suptitle(a.title or os.path.basename(a.cloud), fontsize=11, y=1 - 0.08 / fig_h)
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    fig.savefig(a.out)
    # A palette PNG: the figure has few colours; keeps it small.
    Image.open(a.out).convert("RGB").quantize(colors=192, method=Image.Quantize.MEDIANCUT).save(a.out, optimize=True)
    print(f"wrote {a.out} ({os.path.getsize(a.out) // 1024} KB)", file=sys.stderr)


if __name__ == "__main__":
    main()
