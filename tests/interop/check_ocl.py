"""OpenCAMLib's drop-cutter on an STL at given XY points; print one JSON object on stdout.

Usage: check_ocl.py STL DIAMETER POINTS_JSON

POINTS_JSON holds [[x, y, z], ...]: programmed ball-tip positions. For each (x, y), OpenCAMLib's
BatchDropCutter drops a ball of DIAMETER onto the STL's triangles (trimesh reads them) and returns the
tool-tip height it comes to rest at. The report: the number of points and the extremes of
(OpenCAMLib z - programmed z). On any exception: {"error": "..."} and exit 1.
"""

import json
import sys


def main():
    import opencamlib as ocl
    import trimesh

    stl, diameter, points_file = sys.argv[1], float(sys.argv[2]), sys.argv[3]
    with open(points_file) as f:
        points = json.load(f)
    mesh = trimesh.load(stl, process=False)
    surf = ocl.STLSurf()
    for a, b, c in mesh.triangles:
        surf.addTriangle(ocl.Triangle(ocl.Point(*a), ocl.Point(*b), ocl.Point(*c)))
    cutter = ocl.BallCutter(diameter, 50.0)
    bdc = ocl.BatchDropCutter()
    bdc.setSTL(surf)
    bdc.setCutter(cutter)
    for x, y, _ in points:
        bdc.appendPoint(ocl.CLPoint(x, y, 0.0))
    bdc.run()
    cl = bdc.getCLPoints()
    diffs = [p.z - q[2] for p, q in zip(cl, points)]
    print(json.dumps({"n": len(diffs), "triangles": len(mesh.triangles), "max_diff": max(diffs), "min_diff": min(diffs)}))


if __name__ == "__main__":
    try:
        main()
    except Exception as e:  # noqa: BLE001 - the test shows the message
        print(json.dumps({"error": f"{type(e).__name__}: {e}"}))
        sys.exit(1)
