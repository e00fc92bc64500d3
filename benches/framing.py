#!/usr/bin/env python3
"""Is every shipped look framed? For each rendered frame (PNG) of the given
folders: the fire's extent (pixels that glow: red above 0.25 and at least
0.12 above blue, which the grey character never is), its height as a
fraction of the image, and whether it touches the image's edge (a fire
pixel in the outermost 2 pixels).

The target (issue 26): the head and its fire fill at least a third of the
image height and no fire touches an edge. The fire alone is measured, so a
pass here is a pass with the head too.

Usage: python3 benches/framing.py RENDER_DIR...   (the PNGs of `firehair render`)
Needs ImageMagick's `convert` (it reads the PNGs as raw RGB).
"""
import subprocess
import sys
from pathlib import Path


def fire_box(png):
    size = subprocess.run(["identify", "-format", "%w %h", str(png)], check=True,
                          capture_output=True, text=True).stdout.split()
    w, h = int(size[0]), int(size[1])
    rgb = subprocess.run(["convert", str(png), "-depth", "8", "rgb:-"], check=True,
                         capture_output=True).stdout
    xs, ys = [], []
    for y in range(h):
        row = rgb[3 * w * y: 3 * w * (y + 1)]
        for x in range(w):
            r, b = row[3 * x], row[3 * x + 2]
            if r > 64 and r - b > 30:
                xs.append(x)
                ys.append(y)
    if not xs:
        return w, h, None
    return w, h, (min(xs), min(ys), max(xs), max(ys))


def main():
    worst = 1.0
    touching = 0
    for folder in map(Path, sys.argv[1:]):
        for png in sorted(p for p in folder.glob("*.png") if p.name != "contact_sheet.png"):
            w, h, box = fire_box(png)
            if box is None:
                print(f"{png}: no fire")
                continue
            x0, y0, x1, y1 = box
            fill = (y1 - y0 + 1) / h
            edge = x0 < 2 or y0 < 2 or x1 > w - 3 or y1 > h - 3
            worst = min(worst, fill)
            touching += edge
            print(f"{png.parent.name}/{png.name}: fire {fill:.2f} of the height, "
                  f"x {x0}-{x1}, y {y0}-{y1} of {w}x{h}{', TOUCHES AN EDGE' if edge else ''}")
    print(f"smallest fill {worst:.2f} (target >= 0.33); {touching} frame(s) with fire at an edge")


if __name__ == "__main__":
    main()
