"""Read a PNG with Pillow and look at a horizontal band of it as a reader would look for a line of type.

Usage: check_text_band.py FILE Y0 Y1

The report, for the rows Y0 <= y < Y1: how many rows hold a dark pixel (luminance < 96: black type on
white), the leftmost and rightmost dark column, and the picture's width and height. A line of readable
type is some 12 or more rows tall; type that runs past the edge has its rightmost dark column at the
last one. On any exception: {"error": "..."} and exit 1.
"""

import json
import sys


def main():
    from PIL import Image

    im = Image.open(sys.argv[1])
    im.load()
    grey = im.convert("L")
    y0, y1 = int(sys.argv[2]), int(sys.argv[3])
    px = grey.load()
    rows, lo, hi = 0, None, None
    for y in range(y0, min(y1, grey.height)):
        dark = [x for x in range(grey.width) if px[x, y] < 96]
        if dark:
            rows += 1
            lo = dark[0] if lo is None else min(lo, dark[0])
            hi = dark[-1] if hi is None else max(hi, dark[-1])
    print(json.dumps({"width": im.width, "height": im.height, "dark_rows": rows, "dark_x": [lo, hi]}))


if __name__ == "__main__":
    try:
        main()
    except Exception as e:  # noqa: BLE001 - the test shows the message
        print(json.dumps({"error": f"{type(e).__name__}: {e}"}))
        sys.exit(1)
