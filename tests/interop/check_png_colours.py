"""Read a PNG with Pillow and print one JSON object on stdout.

Usage: check_png.py FILE [R G B ...]

The report: width, height, mode, and for each colour given as R G B triples how many pixels have it.
On any exception: {"error": "..."} and exit 1.
"""

import json
import sys


def main():
    from PIL import Image

    im = Image.open(sys.argv[1])
    im.load()
    rgb = [tuple(int(v) for v in sys.argv[i : i + 3]) for i in range(2, len(sys.argv), 3)]
    counts = {}
    if rgb:
        colours = {c: n for n, c in im.convert("RGB").getcolors(maxcolors=1 << 24)}
        counts = {" ".join(map(str, c)): colours.get(c, 0) for c in rgb}
    print(json.dumps({"width": im.width, "height": im.height, "mode": im.mode, "format": im.format, "counts": counts}))


if __name__ == "__main__":
    try:
        main()
    except Exception as e:  # noqa: BLE001 - the test shows the message
        print(json.dumps({"error": f"{type(e).__name__}: {e}"}))
        sys.exit(1)
