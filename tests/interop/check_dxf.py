"""Judge a DXF file with ezdxf and print one JSON object on stdout.

Usage: check_dxf.py FILE

Reports what a CAD/CAM reader sees: the DXF version, $INSUNITS and $MEASUREMENT, ezdxf's audit
(errors and fixes, each as text), the layers (colour, linetype), model-space entity counts per layer and
type, every CIRCLE and ARC per layer (centre, radius, angles in degrees), every LWPOLYLINE per layer
(closed flag, vertices with bulges, and each bulged segment converted to its arc by ezdxf's own
`bulge_to_arc`), and every TEXT per layer as plain text (ezdxf decodes %%c and \\U+XXXX) and as a box
measured by ezdxf's `text_size` in the font ezdxf resolves for the text's style (`text_font` names
it): [x0, x1, height] for unrotated left-aligned TEXT, x0 the insertion point. The caller asserts; this
script only measures. On any exception it prints {"error": "..."} and exits 1.
"""

import collections
import json
import math
import os
import sys


def main():
    if len(sys.argv) != 2:
        raise SystemExit("usage: check_dxf.py FILE")
    path = sys.argv[1]
    if not os.path.isfile(path):
        raise FileNotFoundError(path)

    import ezdxf
    from ezdxf import decode_dxf_unicode
    from ezdxf.fonts import fonts
    from ezdxf.math import bulge_to_arc
    from ezdxf.tools.text_size import text_size

    doc = ezdxf.readfile(path)
    auditor = doc.audit()
    msp = doc.modelspace()

    counts = collections.defaultdict(collections.Counter)
    circles = collections.defaultdict(list)
    arcs = collections.defaultdict(list)
    polylines = collections.defaultdict(list)
    texts = collections.defaultdict(list)
    text_boxes = collections.defaultdict(list)
    for e in msp:
        layer = e.dxf.layer
        kind = e.dxftype()
        counts[layer][kind] += 1
        if kind == "CIRCLE":
            c = e.dxf.center
            circles[layer].append([c.x, c.y, e.dxf.radius])
        elif kind == "ARC":
            c = e.dxf.center
            arcs[layer].append([c.x, c.y, e.dxf.radius, e.dxf.start_angle, e.dxf.end_angle])
        elif kind == "LWPOLYLINE":
            pts = [[x, y, b] for x, y, _s, _e, b in e.get_points("xyseb")]
            segs = []
            n = len(pts)
            for k in range(n if e.closed else n - 1):
                (x0, y0, b), (x1, y1, _) = pts[k], pts[(k + 1) % n]
                if b:
                    centre, start, end, radius = bulge_to_arc((x0, y0), (x1, y1), b)
                    segs.append([centre.x, centre.y, radius, math.degrees(start), math.degrees(end)])
            polylines[layer].append({"closed": bool(e.closed), "points": pts, "arcs": segs})
        elif kind in ("TEXT", "MTEXT"):
            # plain_text() resolves %%c/%%p/%%d; \U+XXXX is decoded as AutoCAD displays it.
            texts[layer].append(decode_dxf_unicode(e.plain_text()))
            if kind == "TEXT" and e.dxf.get("rotation", 0.0) == 0.0 and e.dxf.get("halign", 0) == 0:
                x = e.dxf.insert.x
                text_boxes[layer].append([x, x + text_size(e).width, e.dxf.height])

    layers = {
        l.dxf.name: {"color": l.dxf.color, "linetype": l.dxf.linetype}
        for l in doc.layers
    }
    report = {
        "file": path,
        "dxfversion": doc.dxfversion,
        "insunits": doc.header.get("$INSUNITS"),
        "measurement": doc.header.get("$MEASUREMENT"),
        "handseed": doc.header.get("$HANDSEED"),
        "audit_errors": [str(x.message) for x in auditor.errors],
        "audit_fixes": [str(x.message) for x in auditor.fixes],
        "layers": layers,
        "counts": {k: dict(sorted(v.items())) for k, v in sorted(counts.items())},
        "circles": dict(circles),
        "arcs": dict(arcs),
        "polylines": dict(polylines),
        "texts": dict(texts),
        "text_boxes": dict(text_boxes),
        "text_font": fonts.find_font_face(doc.styles.get("Standard").dxf.font).filename,
    }
    print(json.dumps(report))


if __name__ == "__main__":
    from json_main import run

    run(main)
