"""Read an Excellon (NC drill) file and print one JSON object on stdout.

Usage: check_drl.py FILE

A strict reader of the subset a drilling machine needs, written from the Excellon format description
(IPC-NC-349 / the common CAM dialect), independent of the writer under test: an M48 header with `;`
comments, METRIC or INCH (with an optional zero-suppression suffix), tool definitions `T<n>C<diameter>`,
`%` ending the header, then G90/G05, tool selections and `X..Y..` hits, ending in M30. Coordinates
must carry a decimal point (so zero suppression cannot change them). Any other line is an error.
Reports the units, the tools with diameters, and every hit as [x, y, tool] in file order.
On any exception it prints {"error": "..."} and exits 1.
"""

import json
import os
import re
import sys


def main():
    if len(sys.argv) != 2:
        raise SystemExit("usage: check_drl.py FILE")
    path = sys.argv[1]
    if not os.path.isfile(path):
        raise FileNotFoundError(path)
    lines = open(path, encoding="ascii").read().splitlines()
    if not lines or lines[0] != "M48":
        raise ValueError("an Excellon file starts with M48")
    units, tools, hits, comments = None, {}, [], []
    tool, header, ended, absolute = None, True, False, False
    for n, line in enumerate(lines[1:], start=2):
        line = line.strip()
        if not line:
            continue
        if ended:
            raise ValueError(f"line {n}: content after M30")
        if header:
            if line.startswith(";"):
                comments.append(line[1:].strip())
            elif m := re.fullmatch(r"(METRIC|INCH)(,(TZ|LZ))?", line):
                units = "mm" if m.group(1) == "METRIC" else "inch"
            elif m := re.fullmatch(r"T(\d+)C(\d*\.\d+|\d+\.\d*)", line):
                tools[int(m.group(1))] = float(m.group(2))
            elif line == "%":
                header = False
            else:
                raise ValueError(f"line {n}: unexpected header line {line!r}")
            continue
        if line in ("G90", "G05"):
            absolute |= line == "G90"
        elif m := re.fullmatch(r"T(\d+)", line):
            tool = int(m.group(1))
            if tool != 0 and tool not in tools:
                raise ValueError(f"line {n}: tool T{tool} was not defined")
        elif m := re.fullmatch(r"X(-?\d*\.\d+|-?\d+\.\d*)Y(-?\d*\.\d+|-?\d+\.\d*)", line):
            if not tool:
                raise ValueError(f"line {n}: a hit before any tool was selected")
            hits.append([float(m.group(1)), float(m.group(2)), tool])
        elif line == "M30":
            ended = True
        else:
            raise ValueError(f"line {n}: unexpected body line {line!r}")
    if not ended:
        raise ValueError("no M30 at the end")
    print(json.dumps({
        "file": path,
        "units": units,
        "absolute": absolute,
        "comments": comments,
        "tools": {str(k): v for k, v in sorted(tools.items())},
        "hits": hits,
    }))


if __name__ == "__main__":
    from json_main import run

    run(main)
