"""Read machining-residual.png with Pillow as a person looks at it and print one JSON object on stdout.

Usage: check_residual_png.py FILE X0 Y0 X1 Y1

The report: width, height, mode; over the box [X0, X1) x [Y0, Y1) (the map, in pixels) the number of
distinct colours, the share of white pixels, the luminance range and its standard deviation (an empty
colour range, a map whose residuals all sit at one end of its scale, has almost no spread), and how many
pixels have the gouge colour (230, 0, 230). On any exception: {"error": "..."} and exit 1.
"""

import json
import sys


def main():
    from PIL import Image

    im = Image.open(sys.argv[1])
    im.load()
    rgb = im.convert("RGB")
    x0, y0, x1, y1 = (int(v) for v in sys.argv[2:6])
    box = rgb.crop((x0, y0, x1, y1))
    colours = box.getcolors(maxcolors=1 << 24)
    n = box.width * box.height
    white = sum(c for c, v in colours if v == (255, 255, 255))
    from PIL import ImageStat

    lum = box.convert("L")
    lo, hi = lum.getextrema()
    spread = ImageStat.Stat(lum).stddev[0]
    gouge = dict((v, c) for c, v in colours).get((230, 0, 230), 0)
    print(
        json.dumps(
            {
                "width": im.width,
                "height": im.height,
                "mode": im.mode,
                "format": im.format,
                "distinct": len(colours),
                "white_share": white / n,
                "luminance": [lo, hi],
                "luminance_stddev": spread,
                "gouge": gouge,
            }
        )
    )


if __name__ == "__main__":
    try:
        main()
    except Exception as e:  # noqa: BLE001 - the test shows the message
        print(json.dumps({"error": f"{type(e).__name__}: {e}"}))
        sys.exit(1)
