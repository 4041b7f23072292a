"""Parse an SVG file with the Python standard library's XML parser and print one JSON object on stdout.

Usage: check_svg.py FILE

Reports the root's width/height (value and unit) and viewBox, and per top-level <g id="..."> group:
element counts by tag, every <circle> as [cx, cy, r], every <path d> (for groups of at most 200 paths)
and every <text> content. Coordinates are reported exactly as written (SVG's y-down frame); the caller
maps them. The caller asserts; this script only measures. On any exception it prints
{"error": "..."} and exits 1.
"""

import collections
import json
import os
import re
import sys
import xml.etree.ElementTree as ET

SVG = "{http://www.w3.org/2000/svg}"


def length(value):
    m = re.fullmatch(r"\s*([-+0-9.eE]+)\s*([a-z%]*)\s*", value or "")
    if not m:
        raise ValueError(f"not an SVG length: {value!r}")
    return float(m.group(1)), m.group(2)


def main():
    if len(sys.argv) != 2:
        raise SystemExit("usage: check_svg.py FILE")
    path = sys.argv[1]
    if not os.path.isfile(path):
        raise FileNotFoundError(path)
    root = ET.parse(path).getroot()
    if root.tag != SVG + "svg":
        raise ValueError(f"root element is {root.tag}, not svg")
    width, wunit = length(root.get("width"))
    height, hunit = length(root.get("height"))
    view_box = [float(v) for v in re.split(r"[\s,]+", root.get("viewBox", "").strip())]

    groups = {}
    for g in root.findall(SVG + "g"):
        gid = g.get("id")
        counts = collections.Counter(el.tag.removeprefix(SVG) for el in g.iter() if el is not g)
        circles = [[float(c.get("cx")), float(c.get("cy")), float(c.get("r"))] for c in g.iter(SVG + "circle")]
        paths = [p.get("d") for p in g.iter(SVG + "path")]
        groups[gid] = {
            "counts": dict(sorted(counts.items())),
            "circles": circles,
            "paths": paths if len(paths) <= 200 else None,
            "texts": ["".join(t.itertext()) for t in g.iter(SVG + "text")],
            "stroke": g.get("stroke"),
        }
    report = {
        "file": path,
        "width": width,
        "width_unit": wunit,
        "height": height,
        "height_unit": hunit,
        "view_box": view_box,
        "title": (root.findtext(SVG + "title") or ""),
        "groups": groups,
    }
    print(json.dumps(report))


if __name__ == "__main__":
    from json_main import run

    run(main)
