"""Render an HTML file in headless Chromium, then measure the screenshot with Pillow; print one JSON object.

Usage: check_html_shot.py HTML PNG [--window W,H] [--colour NAME=#rrggbb[@alpha]]...

Chromium (Debian's `chromium`, or $LENSMOLD_CHROMIUM) opens file://HTML with a fresh profile and every
background-network feature off, as root needs (--no-sandbox), and writes a W x H screenshot to PNG.
The script only measures; the caller decides what is enough:
- `width`, `height`, `non_white` (fraction of pixels that are not white), `dark` (pixels darker than
  #808080 in every channel: text, axes), `last_ink_row` (the lowest row with a non-white pixel: the page
  fits the window when it is well above `height`);
- for every `--colour NAME=#rrggbb[@alpha]`: the colour as drawn over white at that opacity (default 1),
  `colours[NAME]` = {`rgb`, `count` (pixels within 4 per channel of it), `bbox` [x0, y0, x1, y1] of
  those pixels or null}. A plot whose SVG did not render leaves its colours' counts at (near) zero.
On any exception it prints {"error": ...} and exits 1 (json_main's contract).
"""

import argparse
import json
import os
import subprocess
import tempfile

import numpy as np
from PIL import Image

from json_main import run

TOLERANCE = 4
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
    "--force-device-scale-factor=1",
]


def parse_colour(spec):
    name, _, value = spec.partition("=")
    hexa, _, alpha = value.partition("@")
    if not name or len(hexa) != 7 or not hexa.startswith("#"):
        raise ValueError(f"--colour {spec!r}: want NAME=#rrggbb[@alpha]")
    a = float(alpha) if alpha else 1.0
    rgb = [int(hexa[i : i + 2], 16) for i in (1, 3, 5)]
    # SVG fill-opacity composites source-over onto the white page.
    return name, [round(a * c + (1.0 - a) * 255.0) for c in rgb]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("html")
    ap.add_argument("png")
    ap.add_argument("--window", default="1400,3000")
    ap.add_argument("--colour", action="append", default=[])
    args = ap.parse_args()
    html = os.path.abspath(args.html)
    if not os.path.isfile(html):
        raise FileNotFoundError(html)
    colours = dict(parse_colour(c) for c in args.colour)
    chromium = os.environ.get("LENSMOLD_CHROMIUM", "chromium")
    png = os.path.abspath(args.png)
    if os.path.exists(png):
        os.remove(png)
    with tempfile.TemporaryDirectory(prefix="lensmold-chromium-") as profile:
        cmd = [chromium, *FLAGS, f"--user-data-dir={profile}", f"--window-size={args.window}", f"--screenshot={png}", f"file://{html}"]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    if proc.returncode != 0 or not os.path.isfile(png):
        raise RuntimeError(f"chromium exited {proc.returncode} without a screenshot: {proc.stderr[-2000:]}")

    img = np.asarray(Image.open(png).convert("RGB")).astype(np.int16)
    h, w, _ = img.shape
    ink_rows = np.nonzero((img.min(axis=2) < 250).any(axis=1))[0]
    report = {
        "width": w,
        "height": h,
        "non_white": float((img.min(axis=2) < 250).mean()),
        "dark": int((img.max(axis=2) < 128).sum()),
        "last_ink_row": int(ink_rows.max()) if len(ink_rows) else None,
        "colours": {},
    }
    for name, rgb in colours.items():
        hit = (np.abs(img - np.array(rgb, dtype=np.int16)) <= TOLERANCE).all(axis=2)
        ys, xs = np.nonzero(hit)
        bbox = [int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())] if len(xs) else None
        report["colours"][name] = {"rgb": rgb, "count": int(hit.sum()), "bbox": bbox}
    print(json.dumps(report))


if __name__ == "__main__":
    run(main)
