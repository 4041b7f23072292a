"""Judge an STL file (binary or ASCII) with trimesh and print one JSON object on stdout.

Usage: check_stl.py FILE

STL stores every triangle's three corners separately, so the corners are welded by exact equality of
their (f32) coordinates and nothing else: no merging by distance, no removal of degenerate or duplicate
faces, no normal fixing. The report: watertight (every edge used by exactly two triangles), consistent
winding (each such edge used once in each direction), volume (trimesh, and our own signed sum; positive
means outward normals), triangle/vertex/edge counts, bounds, Euler number, zero-area triangles and how
many stored facet normals disagree with the winding. On any exception: {"error": "..."} and exit 1.
"""

import json
import sys


def weld(corners):
    """Exact weld: corners with identical coordinates become one vertex, anything else stays apart.
    Sorting the coordinates' bit patterns (after +0.0 folds -0.0 into 0.0) is np.unique(axis=0)
    without its 10 s on a million triangles."""
    import numpy as np

    keys = np.ascontiguousarray(corners + 0.0).view(np.uint64)
    order = np.lexsort(keys.T[::-1])
    sorted_keys = keys[order]
    starts = np.ones(len(keys), dtype=bool)
    starts[1:] = (sorted_keys[1:] != sorted_keys[:-1]).any(axis=1)
    inverse = np.empty(len(keys), dtype=np.int64)
    inverse[order] = np.cumsum(starts) - 1
    return corners[order[starts]], inverse.reshape(-1, 3)


def main():
    if len(sys.argv) != 2:
        raise SystemExit("usage: check_stl.py FILE")
    import numpy as np
    import trimesh
    from trimesh.exchange.stl import load_stl

    with open(sys.argv[1], "rb") as f:
        raw = load_stl(f)
    vertices, faces = weld(np.asarray(raw["vertices"], dtype=np.float64).reshape(-1, 3))
    mesh = trimesh.Trimesh(vertices=vertices, faces=faces, process=False, validate=False)

    a, b, c = (vertices[faces[:, i]] for i in range(3))
    cross = np.cross(b - a, c - a)
    signed_volume = float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)
    stored = np.asarray(raw.get("face_normals", np.zeros((0, 3))), dtype=np.float64).reshape(-1, 3)
    disagree = 0
    if len(stored) == len(faces):
        dots = np.einsum("ij,ij->i", stored, cross)
        # A zero stored normal means "compute it yourself": not a disagreement.
        disagree = int(((dots < 0) & (np.abs(stored).sum(axis=1) > 0)).sum())

    lo, hi = (vertices.min(axis=0), vertices.max(axis=0)) if len(vertices) else (np.zeros(3), np.zeros(3))
    print(json.dumps({
        "file": sys.argv[1],
        "n_triangles": int(len(faces)),
        "n_vertices": int(len(vertices)),
        "n_edges": int(len(mesh.edges_unique)),
        "is_watertight": bool(mesh.is_watertight),
        "is_winding_consistent": bool(mesh.is_winding_consistent),
        "euler_number": int(mesh.euler_number),
        "volume": float(mesh.volume),
        "signed_volume": signed_volume,
        "outward": signed_volume > 0,
        "area": float(np.linalg.norm(cross, axis=1).sum() / 2.0),
        "n_degenerate": int((np.linalg.norm(cross, axis=1) == 0).sum()),
        "n_normals_disagree": disagree,
        "bounds": {"min": lo.tolist(), "max": hi.tolist()},
    }))


if __name__ == "__main__":
    from json_main import run

    run(main)
