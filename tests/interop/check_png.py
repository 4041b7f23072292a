"""Read PNG files with Pillow and print one JSON object on stdout; or write a test scene with Pillow.

Usage: check_png.py FILE...          report each file
       check_png.py --make FILE W H R,G,B   write a W x H RGB PNG of one colour (a user scene)

Per file: `size` [width, height], `mode` (Pillow's: L grey, RGB), `srgb` (whether an sRGB chunk was
read), `row` (the middle row's pixel values: numbers for L, [r, g, b] lists for RGB), `distinct` (how
many distinct pixel values the image has), `min` and `max` (over all samples). The caller asserts;
this script only reads. On any exception it prints {"error": "..."} and exits 1.
"""

import json
import sys

from PIL import Image


def report(path):
    with Image.open(path) as im:
        im.load()
        w, h = im.size
        px = list(im.getdata())
        row = px[(h // 2) * w:(h // 2 + 1) * w]
        flat = [v for p in px for v in (p if isinstance(p, tuple) else (p,))]
        return {
            "size": [w, h],
            "mode": im.mode,
            "srgb": "srgb" in im.info,
            "row": [list(p) if isinstance(p, tuple) else p for p in row],
            "distinct": len(set(px)),
            "min": min(flat),
            "max": max(flat),
        }


def main(argv):
    if argv[:1] == ["--make"]:
        path, w, h, rgb = argv[1], int(argv[2]), int(argv[3]), tuple(int(v) for v in argv[4].split(","))
        Image.new("RGB", (w, h), rgb).save(path)
        return {"wrote": path}
    return {"files": {path: report(path) for path in argv}}


if __name__ == "__main__":
    try:
        print(json.dumps(main(sys.argv[1:])))
    except Exception as e:  # report, do not trace back: the caller shows it
        print(json.dumps({"error": f"{type(e).__name__}: {e}"}))
        sys.exit(1)
