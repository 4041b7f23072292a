"""Parse an SVG file with the Python standard library's XML parser, measure its text in a real font, and
print one JSON object on stdout.

Usage: check_svg.py FILE

Reports the root's width/height (value and unit) and viewBox, and per top-level <g id="..."> group:
element counts by tag, every <circle> as [cx, cy, r], every <path d> (for groups of at most 200 paths),
every <text> content, the group's other attributes (namespaced ones as prefix:name), the XML comment
just before the group (or null), and every unrotated <text> as a box [x0, x1, y_top, y_bottom,
font_size]: the advance widths of its characters and the font's ascent and descent at its font-size,
placed by its text-anchor.

The font is DejaVu Sans as ezdxf's font manager finds it (what `sans-serif` resolves to on most Linux
systems, fontconfig's choice here, and wider than Arial or Liberation Sans); `font` names the file
used. A character the font lacks counts 1 em. Coordinates are reported exactly as written (SVG's y-down
frame); the caller maps them. The caller asserts; this script only measures. On any exception it prints
{"error": "..."} and exits 1.
"""

import collections
import json
import os
import re
import sys
import xml.etree.ElementTree as ET

SVG = "{http://www.w3.org/2000/svg}"
PREFIXES = {"{http://www.inkscape.org/namespaces/inkscape}": "inkscape:"}


def attribute_name(name):
    for uri, prefix in PREFIXES.items():
        if name.startswith(uri):
            return prefix + name[len(uri):]
    return name


class Font:
    """Advance widths and vertical extent of one TrueType face, in ems."""

    def __init__(self):
        from ezdxf.fonts import fonts

        ttf = fonts.font_manager.get_ttf_font("DejaVuSans.ttf")
        self.file = ttf.reader.file.name
        self.upm = ttf["head"].unitsPerEm
        self.cmap = ttf.getBestCmap()
        self.advance = ttf["hmtx"]
        self.ascent = ttf["hhea"].ascent / self.upm
        self.descent = -ttf["hhea"].descent / self.upm

    def width(self, text):
        units = sum(self.advance[self.cmap[ord(c)]][0] if ord(c) in self.cmap else self.upm for c in text)
        return units / self.upm

    def box(self, el):
        """[x0, x1, y_top, y_bottom, font_size] of an unrotated <text> element, in user units."""
        if el.get("transform"):
            raise ValueError("rotated text is not measured")
        size, _ = length(el.get("font-size"))
        x, y = float(el.get("x")), float(el.get("y"))
        w = self.width("".join(el.itertext())) * size
        x0 = {"start": x, "middle": x - 0.5 * w, "end": x - w}[el.get("text-anchor", "start")]
        return [x0, x0 + w, y - self.ascent * size, y + self.descent * size, size]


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
    root = ET.parse(path, ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))).getroot()
    if root.tag != SVG + "svg":
        raise ValueError(f"root element is {root.tag}, not svg")
    width, wunit = length(root.get("width"))
    height, hunit = length(root.get("height"))
    view_box = [float(v) for v in re.split(r"[\s,]+", root.get("viewBox", "").strip())]

    font = Font()
    groups = {}
    previous = None
    for g in root:
        if g.tag != SVG + "g":
            previous = g
            continue
        gid = g.get("id")
        comment = previous.text if previous is not None and previous.tag is ET.Comment else None
        previous = g
        counts = collections.Counter(
            el.tag.removeprefix(SVG) for el in g.iter() if el is not g and el.tag is not ET.Comment
        )
        circles = [[float(c.get("cx")), float(c.get("cy")), float(c.get("r"))] for c in g.iter(SVG + "circle")]
        paths = [p.get("d") for p in g.iter(SVG + "path")]
        groups[gid] = {
            "counts": dict(sorted(counts.items())),
            "circles": circles,
            "paths": paths if len(paths) <= 200 else None,
            "texts": ["".join(t.itertext()) for t in g.iter(SVG + "text")],
            "text_boxes": [font.box(t) for t in g.iter(SVG + "text") if not t.get("transform")],
            "stroke": g.get("stroke"),
            "attributes": {attribute_name(k): v for k, v in sorted(g.attrib.items()) if k not in ("id", "stroke")},
            "comment": comment,
        }
    report = {
        "file": path,
        "width": width,
        "width_unit": wunit,
        "height": height,
        "height_unit": hunit,
        "view_box": view_box,
        "title": (root.findtext(SVG + "title") or ""),
        "font": font.file,
        "groups": groups,
    }
    print(json.dumps(report))


if __name__ == "__main__":
    from json_main import run

    run(main)
