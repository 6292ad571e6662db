#!/usr/bin/env python3
"""Overlay two motion-tip runs' first candidates and the true tip on a few frames (2 x 2 grid),
e.g. the paper's strongest against the distal choice (docs/motion-tip.md):

  toolframe motion-tip --dataset D --out A --distal-fraction 0
  toolframe motion-tip --dataset D --out B
  scripts/plot_motion_tip_choice.py D A/detections.jsonl B/detections.jsonl 00005,00020,00040,00075 out.jpg [CROP]

With CROP (px), each tile is the image within CROP px (across; 3/4 of it up and down) of the true
tip, enlarged to the tile: for differences of a few pixels.

Magenta circle: the truth (truth.json's tip_px.image), magenta squares its visible other_tips (a
hammer's second end); red: run A's first candidate; green: run B's. Needs PIL (Debian python3-pil, scripts/setup.sh)."""
import glob
import json
import os
import sys

from PIL import Image, ImageDraw


def first_candidates(path):
    out = {}
    for line in open(path):
        d = json.loads(line)
        if d.get("candidates"):
            out[d["frame"]] = d["candidates"][0]["px"]
    return out


def main():
    if len(sys.argv) not in (6, 7):
        sys.exit(__doc__)
    dataset, run_a, run_b, frames, out = sys.argv[1:6]
    crop = float(sys.argv[6]) if len(sys.argv) == 7 else 0.0
    truth = {t["id"]: t for t in json.load(open(os.path.join(dataset, "truth.json")))["frames"]}
    a, b = first_candidates(run_a), first_candidates(run_b)
    tiles = []
    for f in frames.split(",")[:4]:
        image = Image.open(glob.glob(os.path.join(dataset, "images", f + ".*"))[0]).convert("RGB")
        tip = truth.get(f, {}).get("tip_px", {}).get("image")
        # The drawing's frame: the whole image, or the crop around the truth, mapped to 480 x 360.
        if crop > 0 and tip:
            x0, y0, w, h = tip[0] - crop, tip[1] - 0.75 * crop, 2 * crop, 1.5 * crop
        else:
            x0, y0, w, h = 0.0, 0.0, image.width, image.height
        image = image.transform((480, 360), Image.EXTENT, (x0, y0, x0 + w, y0 + h), Image.BICUBIC)
        draw = ImageDraw.Draw(image)

        def at(p):
            return (p[0] - x0) * 480.0 / w, (p[1] - y0) * 360.0 / h

        if tip:
            x, y = at(tip)
            draw.ellipse([x - 9, y - 9, x + 9, y + 9], outline=(255, 0, 255), width=3)
        for other in truth.get(f, {}).get("other_tips", []):
            if other.get("tip_visible") and other.get("tip_px", {}).get("image"):
                x, y = at(other["tip_px"]["image"])
                draw.rectangle([x - 8, y - 8, x + 8, y + 8], outline=(255, 0, 255), width=3)
        for run, colour in ((a, (255, 40, 40)), (b, (40, 255, 40))):
            if f in run:
                x, y = at(run[f])
                draw.ellipse([x - 5, y - 5, x + 5, y + 5], fill=colour, outline=(0, 0, 0))
        draw.rectangle([0, 0, 330, 22], fill=(0, 0, 0))
        draw.text((5, 5), f"frame {f}: magenta truth, red A, green B", fill=(255, 255, 255))
        tiles.append(image)
    grid = Image.new("RGB", (960, 360 * ((len(tiles) + 1) // 2)))
    for i, t in enumerate(tiles):
        grid.paste(t, ((i % 2) * 480, (i // 2) * 360))
    grid.save(out, quality=85)


if __name__ == "__main__":
    main()
