"""Parse an SVG file with the Python standard library's XML parser and print one JSON object on stdout:
`{"root": tag, "texts": [{"text", "x", "y", "anchor", "transform", "panel"}, ...]}`, every <text> element
in document order with its attributes as written (numbers as floats, missing ones null) and the index of
the <svg> nested in the root that holds it (a figure's panel; null outside any). The caller
asserts; this script only reads. On any exception it prints {"error": "..."} and exits 1.

Usage: svg_texts.py FILE
"""

import json
import sys
import xml.etree.ElementTree as ET

SVG = "{http://www.w3.org/2000/svg}"


def main(path):
    root = ET.parse(path).getroot()
    # A text inside the k-th <svg> nested in the root (a panel of a figure) has "panel": k; null outside.
    panel_of = {}
    for k, nested in enumerate(c for c in root if c.tag == SVG + "svg"):
        for t in nested.iter(SVG + "text"):
            panel_of[id(t)] = k
    texts = []
    for t in root.iter(SVG + "text"):
        number = lambda k: float(t.get(k)) if t.get(k) is not None else None
        texts.append(
            {
                "text": "".join(t.itertext()),
                "x": number("x"),
                "y": number("y"),
                "anchor": t.get("text-anchor"),
                "transform": t.get("transform"),
                "panel": panel_of.get(id(t)),
            }
        )
    return {"root": root.tag, "texts": texts}


if __name__ == "__main__":
    try:
        print(json.dumps(main(sys.argv[1])))
    except Exception as e:  # report, do not trace back: the caller shows the message
        print(json.dumps({"error": f"{type(e).__name__}: {e}"}))
        sys.exit(1)
