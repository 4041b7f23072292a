"""Judge a STEP file with OpenCASCADE (OCP) and print one JSON object on stdout.

Usage: check_step.py FILE [--volume-eps EPS]

Reports what a CAD/CAM reader would see: the read and transfer status, every fail/warning message that
OpenCASCADE's STEP reader attaches to the model (load checks) or to the translation (transfer checks), any
text OpenCASCADE printed on the console while reading, the schema named in the header, entity counts by
type, the number of solids/shells/faces, BRepCheck validity, faces by surface type (and sphere radii),
volume, area and the tight (optimal) bounding box in mm. The caller asserts; this script only measures.
On any exception it prints {"error": "..."} and exits 1.
"""

import argparse
import collections
import json
import os
import re
import sys
import tempfile


def parse_text(path):
    """Header schema and DATA-section entity ids/types, read from the text itself (OCP renumbers)."""
    with open(path, "rb") as f:
        text = f.read().decode("latin-1")
    m = re.search(r"FILE_SCHEMA\s*\(\s*\(\s*'([^']*)'", text)
    schema = m.group(1) if m else None
    data = text.split("DATA;", 1)[1] if "DATA;" in text else ""
    ids, types = [], collections.Counter()
    for m in re.finditer(r"#(\d+)\s*=\s*([A-Za-z0-9_]*)\s*\(", data):
        ids.append(int(m.group(1)))
        # A complex entity `#n=(A() B() ...)` has no leading keyword.
        types[m.group(2).upper() or "(COMPLEX)"] += 1
    return schema, ids, dict(sorted(types.items()))


class CaptureFd:
    """Collect what C++ code writes to fds 1 and 2 (OCCT prints reader errors there, not via Python)."""

    def __enter__(self):
        sys.stdout.flush()
        sys.stderr.flush()
        self.tmp = tempfile.TemporaryFile()
        self.saved = [os.dup(1), os.dup(2)]
        os.dup2(self.tmp.fileno(), 1)
        os.dup2(self.tmp.fileno(), 2)
        return self

    def __exit__(self, *exc):
        sys.stdout.flush()
        sys.stderr.flush()
        os.dup2(self.saved[0], 1)
        os.dup2(self.saved[1], 2)
        for fd in self.saved:
            os.close(fd)
        self.tmp.seek(0)
        raw = self.tmp.read().decode("utf-8", "replace")
        # Drop ANSI colour codes that OCCT's console printer adds.
        self.lines = [l for l in re.sub(r"\x1b\[[0-9;]*m", "", raw).splitlines() if l.strip()]
        return False


def check_messages(stage, iterator, model, ids):
    """Flatten an Interface_CheckIterator into a list of {stage, kind, entity, type, text}."""
    out = []
    iterator.Start()
    while iterator.More():
        check, num = iterator.Value(), iterator.Number()
        entity = f"#{ids[num - 1]}" if 0 < num <= len(ids) else None
        etype = model.Value(num).DynamicType().Name() if 0 < num <= model.NbEntities() else None
        for kind, n, get in (("fail", check.NbFails(), check.CFail), ("warning", check.NbWarnings(), check.CWarning)):
            for i in range(1, n + 1):
                out.append({"stage": stage, "kind": kind, "entity": entity, "type": etype, "text": get(i, True)})
        iterator.Next()
    return out


def pcurve_deviation(shape, samples):
    """Max distance from points of each edge's pcurve (on each non-planar face) to the edge's 3D curve. BRepCheck samples only 23 points, where an interpolated pcurve is exact by construction; the
    reader approximates pcurves on spheres, and their error between those points biases volume/area."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve2d
    from OCP.GeomAPI import GeomAPI_ProjectPointOnCurve
    from OCP.BRep import BRep_Tool
    from OCP.GeomAbs import GeomAbs_Plane
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    worst, faces = 0.0, TopExp_Explorer(shape, TopAbs_FACE)
    while faces.More():
        face = TopoDS.Face(faces.Current())
        if BRepAdaptor_Surface(face).GetType() != GeomAbs_Plane:
            surf = BRep_Tool.Surface_s(face)
            edges = TopExp_Explorer(face, TopAbs_EDGE)
            while edges.More():
                edge = TopoDS.Edge(edges.Current())
                if not BRep_Tool.Degenerated_s(edge):
                    c3 = BRep_Tool.Curve_s(edge, 0.0, 0.0)
                    c2 = BRepAdaptor_Curve2d(edge, face)
                    a, b = c2.FirstParameter(), c2.LastParameter()
                    # Midpoints of `samples` equal steps: away from the ends, where interpolants are exact.
                    for i in range(samples):
                        uv = c2.Value(a + (b - a) * (i + 0.5) / samples)
                        proj = GeomAPI_ProjectPointOnCurve(surf.Value(uv.X(), uv.Y()), c3)
                        worst = max(worst, proj.LowerDistance())
                edges.Next()
        faces.Next()
    return worst


def corners(box):
    lo, hi = box.CornerMin(), box.CornerMax()
    return {"min": [lo.X(), lo.Y(), lo.Z()], "max": [hi.X(), hi.Y(), hi.Z()]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("--volume-eps", type=float, default=None,
                    help="use adaptive Gauss integration with this relative error (default: fixed order)")
    ap.add_argument("--pcurve-samples", type=int, default=24,
                    help="samples per edge for pcurve_max_deviation (0: skip)")
    args = ap.parse_args()
    if not os.path.isfile(args.file):
        raise FileNotFoundError(args.file)

    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.BRepBndLib import BRepBndLib
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.BRepGProp import BRepGProp
    from OCP.BRep import BRep_Tool
    from OCP.Bnd import Bnd_Box
    from OCP.GeomAbs import GeomAbs_Sphere, GeomAbs_Cylinder
    from OCP.GProp import GProp_GProps
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.OCP.collections import Sequence_TCollection_AsciiString as Seq
    from OCP.STEPControl import STEPControl_Reader
    from OCP.TopAbs import TopAbs_FACE, TopAbs_SHELL, TopAbs_SOLID
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    schema, ids, entity_types = parse_text(args.file)
    reader = STEPControl_Reader()
    with CaptureFd() as console:
        status = reader.ReadFile(args.file)
        model = reader.StepModel()
        ws = reader.WS()
        # ModelCheckList(complete=True) adds the syntax/header checks to the per-entity semantic ones.
        messages = check_messages("load", ws.ModelCheckList(True), model, ids)
        n_roots = reader.TransferRoots() if status == IFSelect_RetDone else 0
        tp = ws.TransferReader().TransientProcess()
        if tp is not None:
            messages += check_messages("transfer", tp.CheckList(False), model, ids)
    units = [Seq(), Seq(), Seq()]
    if status == IFSelect_RetDone:
        reader.FileUnits(*units)

    report = {
        "file": args.file,
        "read_status": str(status).split(".")[-1],
        "read_ok": status == IFSelect_RetDone,
        "schema": schema,
        "length_units": [units[0].Value(i).ToCString() for i in range(1, units[0].Length() + 1)],
        "entity_types": entity_types,
        "n_entities": len(ids),
        "roots_transferred": n_roots,
        "n_shapes": reader.NbShapes(),
        "messages": messages,
        "n_fails": sum(m["kind"] == "fail" for m in messages),
        "n_warnings": sum(m["kind"] == "warning" for m in messages),
        "console": console.lines,
    }
    report["clean"] = (report["read_ok"] and n_roots > 0 and not messages and not console.lines)

    if reader.NbShapes() > 0:
        shape = reader.OneShape()

        def count(kind):
            exp, n = TopExp_Explorer(shape, kind), 0
            while exp.More():
                n, _ = n + 1, exp.Next()
            return n

        shells_closed, exp = 0, TopExp_Explorer(shape, TopAbs_SHELL)
        while exp.More():
            shells_closed += BRep_Tool.IsClosed_s(exp.Current())
            exp.Next()

        face_types, sphere_radii, cylinder_radii = collections.Counter(), collections.Counter(), collections.Counter()
        exp = TopExp_Explorer(shape, TopAbs_FACE)
        while exp.More():
            surf = BRepAdaptor_Surface(TopoDS.Face(exp.Current()))
            kind = surf.GetType()
            face_types[str(kind).split(".")[-1].removeprefix("GeomAbs_").lower()] += 1
            if kind == GeomAbs_Sphere:
                sphere_radii[repr(round(surf.Sphere().Radius(), 9))] += 1
            elif kind == GeomAbs_Cylinder:
                cylinder_radii[repr(round(surf.Cylinder().Radius(), 9))] += 1
            exp.Next()

        props = GProp_GProps()
        if args.volume_eps is None:
            BRepGProp.VolumeProperties_s(shape, props)
            volume_error = None
        else:
            volume_error = BRepGProp.VolumeProperties_s(shape, props, args.volume_eps)
        area_props = GProp_GProps()
        BRepGProp.SurfaceProperties_s(shape, area_props)

        box = Bnd_Box()
        box.SetGap(0.0)
        # Optimal: tight on curved faces (plain Add pads spheres by their control net / tolerance).
        BRepBndLib.AddOptimal_s(shape, box, False, False)

        report.update({
            "n_solids": count(TopAbs_SOLID),
            "n_shells": count(TopAbs_SHELL),
            "n_shells_closed": shells_closed,
            "n_faces": count(TopAbs_FACE),
            "valid": BRepCheck_Analyzer(shape).IsValid(),
            "face_types": dict(sorted(face_types.items())),
            "sphere_radii": dict(sorted(sphere_radii.items())),
            "cylinder_radii": dict(sorted(cylinder_radii.items())),
            "volume": props.Mass(),
            "volume_error": volume_error,
            "area": area_props.Mass(),
            "pcurve_max_deviation": pcurve_deviation(shape, args.pcurve_samples) if args.pcurve_samples else None,
            "bbox": None if box.IsVoid() else corners(box),
        })
    print(json.dumps(report))


if __name__ == "__main__":
    from json_main import run

    run(main)
