"""Parse an SVG file with the Python standard library's XML parser and print one JSON object on stdout:
`{"root": tag, "texts": [{"text", "x", "y", "anchor", "transform"}, ...]}`, every <text> element in
document order with its attributes as written (numbers as floats, missing ones null). The caller
asserts; this script only reads. On any exception it prints {"error": "..."} and exits 1.

Usage: svg_texts.py FILE
"""

import json
import sys
import xml.etree.ElementTree as ET

SVG = "{http://www.w3.org/2000/svg}"


def main(path):
    root = ET.parse(path).getroot()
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
            }
        )
    return {"root": root.tag, "texts": texts}


if __name__ == "__main__":
    try:
        print(json.dumps(main(sys.argv[1])))
    except Exception as e:  # report, do not trace back: the caller shows the message
        print(json.dumps({"error": f"{type(e).__name__}: {e}"}))
        sys.exit(1)
